//! `horde list [WHAT]`: what is built in: the robots (or one robot's channels and actions),
//! the feature presets and the learners.

use std::process::ExitCode;

use anyhow::Result;
use horde_twin::horde::LearnerKind;
use horde_twin::horde::features::{self, ChannelRange};
use horde_twin::robot::{
    ActionSet, Legend, create_actions, create_legend, critterbot_actions, critterbot_legend,
};

use super::choice::choice;

#[derive(Debug, clap::Args)]
pub struct ListArgs {
    /// What to list (everything but a robot's channels when omitted).
    #[arg(value_parser = choice::<Topic>("topic"))]
    pub what: Option<Topic>,
}

/// What `horde list` shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Topic {
    /// The robots a scenario can name.
    Robots,
    /// The feature presets and their sizes.
    Presets,
    /// The learners a demon can use.
    Learners,
    /// The simulated Critterbot's channels and actions.
    Critterbot,
    /// The simulated Create's channels and actions.
    Create,
    /// What a recorded log provides.
    Replay,
}

pub fn run(args: &ListArgs) -> Result<ExitCode> {
    match args.what {
        None => {
            robots();
            presets()?;
            learners();
        }
        Some(Topic::Robots) => robots(),
        Some(Topic::Presets) => presets()?,
        Some(Topic::Learners) => learners(),
        Some(Topic::Critterbot) => robot("critterbot", &critterbot_legend(), &critterbot_actions()),
        Some(Topic::Create) => robot("create", &create_legend(), &create_actions()),
        Some(Topic::Replay) => println!(
            "replay: a recorded CSV log (a time column, one column per channel, optional \
             `action` and `mu`); its channels are the log's columns, with the legend given in \
             the scenario, read from a robot.json, or inferred from the readings"
        ),
    }
    Ok(ExitCode::SUCCESS)
}

fn robots() {
    println!("robots:");
    println!(
        "  {:<20} {} channels, {} actions (simulated)",
        "critterbot",
        critterbot_legend().len(),
        critterbot_actions().len()
    );
    println!(
        "  {:<20} {} channels, {} actions (simulated)",
        "create",
        create_legend().len(),
        create_actions().len()
    );
    println!(
        "  {:<20} the Create through its serial driver (`port` or `tcp`)",
        "create-serial"
    );
    println!("  {:<20} a recorded CSV log", "replay");
}

fn presets() -> Result<()> {
    println!("feature presets:");
    for name in features::PRESETS {
        let spec = features::preset(name).expect("listed presets exist");
        // The presets read the Critterbot's channels; the sizes do not depend on the ranges.
        let channels: Vec<ChannelRange> = critterbot_legend()
            .names()
            .map(|c| ChannelRange::new(c, 0.0, 1.0))
            .collect();
        let f = spec.build(&channels, &[])?;
        let active = f
            .active_count()
            .map_or("varies".to_owned(), |a| a.to_string());
        println!("  {name:<20} n = {}, active = {active}", f.n());
    }
    Ok(())
}

fn learners() {
    println!("learners:");
    for kind in LearnerKind::ALL {
        println!("  {:<16} {}", kind.to_string(), kind.paper_name());
    }
}

/// One simulated robot's channels (with units and ranges) and actions.
fn robot(name: &str, legend: &Legend, actions: &ActionSet) {
    println!(
        "{name}: {} channels, a sensor cycle of {} s",
        legend.len(),
        legend.cycle_seconds()
    );
    println!(
        "  {:<22} {:<6} {:>10} {:>10}  kind",
        "channel", "unit", "min", "max"
    );
    for c in legend.iter() {
        println!(
            "  {:<22} {:<6} {:>10} {:>10}  {}",
            c.name, c.unit, c.min, c.max, c.kind
        );
    }
    println!("actions:");
    for (i, a) in actions.names().iter().enumerate() {
        println!("  {i:<3} {a}");
    }
}

//! `[checks.action_after_event]`: how often the behaviour chose an action just after an event
//! against just before it, and with `while_ude_of`, whether it kept choosing it while a demon's
//! UDE stayed high (thesis §9.2, Fig. 9.6: the Create rotates until the surprise of the added load
//! subsides).

use serde::{Deserialize, Serialize};

use super::report::CheckResult;

/// `[checks.action_after_event]`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionEventCheck {
    pub action: usize,
    pub action_name: String,
    pub event: String,
    pub event_tick: u64,
    /// Ticks compared after the event, and before it.
    pub window: u64,
    pub window_before: u64,
    pub ratio_at_least: Option<f64>,
    /// The stretch after the event while a demon's UDE is high.
    pub while_above: Option<WhileAboveCheck>,
}

/// `[checks.action_after_event]`'s `while_ude_of`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct WhileAboveCheck {
    /// The demon (its index in the scenario) and its name.
    pub demon: usize,
    pub demon_name: String,
    pub above: f64,
    /// Ticks the run of the action must last.
    pub run_at_least: u64,
}

/// `summary.json`'s `"action_event"`: how often an action was chosen around an event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionEvent {
    pub action: String,
    pub event: String,
    pub event_tick: u64,
    pub window: u64,
    pub window_before: u64,
    /// The fraction of the `window_before` ticks before the event, and of the `window` ticks
    /// after it, that chose `action`.
    pub fraction_before: f64,
    pub fraction_after: f64,
    /// `fraction_after / fraction_before` (with at least one tick counted before).
    pub ratio: f64,
    /// The longest runs of consecutive ticks choosing `action` in each window (thesis §9.2:
    /// "an extended counter-clockwise rotation").
    pub longest_run_before: usize,
    pub longest_run_after: usize,
    /// With `while_ude_of`: the stretch after the event while that demon's UDE is high.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub while_above: Option<WhileAbove>,
}

/// `summary.json`'s `"action_event"."while_above"`: the first tick at or after the event on
/// which the demon's UDE reached `above` (`reached`, in ticks after the event; `null` if it never
/// did), the unbroken run of the action around that tick (`run_ticks`: its length, 0 if the
/// action was not being taken; `run_from`: its first tick, after the event), and the demon's UDE
/// on the tick after the run ended (`ude_after_run`; `null` if the run lasted to the end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WhileAbove {
    pub demon: String,
    pub above: f64,
    pub reached: Option<u64>,
    pub run_from: Option<u64>,
    pub run_ticks: u64,
    pub ude_after_run: Option<f64>,
}

/// Measures and judges `[checks.action_after_event]` on the actions of the run and, with
/// `while_ude_of`, that demon's UDE on each tick (as the behaviour saw it when it chose).
pub(crate) fn action_event(
    c: &ActionEventCheck,
    actions: &[usize],
    ude: &[f64],
) -> (ActionEvent, Vec<CheckResult>) {
    let e = c.event_tick as usize;
    let w = c.window as usize;
    let slice = |range: std::ops::Range<usize>| {
        &actions[range.start.min(actions.len())..range.end.min(actions.len())]
    };
    let count = |s: &[usize]| (s.iter().filter(|&&a| a == c.action).count(), s.len());
    let longest = |s: &[usize]| {
        s.split(|&a| a != c.action)
            .map(<[usize]>::len)
            .max()
            .unwrap_or(0)
    };
    let before = slice(e.saturating_sub(c.window_before as usize)..e);
    let after = slice(e..e + w);
    let (n_before, len_before) = count(before);
    let (n_after, len_after) = count(after);
    let f = |n: usize, len: usize| if len == 0 { 0.0 } else { n as f64 / len as f64 };
    let fraction_before = f(n_before, len_before);
    let fraction_after = f(n_after, len_after);
    // With no tick of the action before, count one: the ratio stays finite and conservative.
    let ratio = fraction_after / f(n_before.max(1), len_before.max(1));
    let while_above = c.while_above.as_ref().map(|w| {
        let n = ude.len().min(actions.len());
        let reached = (e..n).find(|&t| ude[t].is_finite() && ude[t] >= w.above);
        let (run_from, run_ticks, ude_after_run) = match reached {
            Some(t) if actions[t] == c.action => {
                let start = (0..t)
                    .rev()
                    .find(|&s| actions[s] != c.action)
                    .map_or(0, |s| s + 1);
                let end = (t..n).find(|&s| actions[s] != c.action).unwrap_or(n);
                (
                    Some(start.saturating_sub(e) as u64),
                    (end - start) as u64,
                    ude.get(end).copied().filter(|_| end < n),
                )
            }
            _ => (None, 0, None),
        };
        WhileAbove {
            demon: w.demon_name.clone(),
            above: w.above,
            reached: reached.map(|t| (t - e) as u64),
            run_from,
            run_ticks,
            ude_after_run,
        }
    });
    let mut checks = Vec::new();
    if let Some(k) = c.ratio_at_least {
        checks.push(CheckResult {
            check: format!(
                "action_after_event: {} chosen ≥ {k} × as often in the {} ticks after {} as in \
                 the {} before",
                c.action_name, c.window, c.event, c.window_before
            ),
            limit: k,
            value: Some(ratio),
            passed: ratio >= k,
        });
    }
    if let (Some(w), Some(m)) = (&c.while_above, &while_above) {
        let subsided = m.ude_after_run.is_some_and(|u| u < w.above);
        checks.push(CheckResult {
            check: format!(
                "action_after_event: when {}'s UDE first reaches {} after {}, {} is being chosen \
                 and goes on for ≥ {} ticks in all, until the UDE is below {} again",
                w.demon_name, w.above, c.event, c.action_name, w.run_at_least, w.above
            ),
            limit: w.run_at_least as f64,
            // The run's length, or none when the UDE never reached the level.
            value: m.reached.map(|_| m.run_ticks as f64),
            passed: m.reached.is_some() && m.run_ticks >= w.run_at_least && subsided,
        });
    }
    let measured = ActionEvent {
        action: c.action_name.clone(),
        event: c.event.clone(),
        event_tick: c.event_tick,
        window: c.window,
        window_before: c.window_before,
        fraction_before,
        fraction_after,
        ratio,
        longest_run_before: longest(before),
        longest_run_after: longest(after),
        while_above,
    };
    (measured, checks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_fractions_compare_the_windows() {
        let c = ActionEventCheck {
            action: 2,
            action_name: "rotate_left".into(),
            event: "add_load".into(),
            event_tick: 10,
            window: 5,
            window_before: 5,
            ratio_at_least: Some(2.0),
            while_above: None,
        };
        let actions = [0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 2, 2, 2, 0, 0];
        let (m, result) = action_event(&c, &actions, &[]);
        assert_eq!(m.fraction_before, 0.2);
        assert_eq!(m.fraction_after, 0.8);
        assert_eq!(m.ratio, 4.0);
        assert_eq!((m.longest_run_before, m.longest_run_after), (1, 4));
        assert_eq!(result.len(), 1);
        assert!(result[0].passed);
    }

    #[test]
    fn the_action_is_judged_while_the_ude_is_high_after_the_event() {
        let c = ActionEventCheck {
            action: 2,
            action_name: "rotate_left".into(),
            event: "add_load".into(),
            event_tick: 4,
            window: 4,
            window_before: 4,
            ratio_at_least: None,
            while_above: Some(WhileAboveCheck {
                demon: 1,
                demon_name: "rotate".into(),
                above: 0.2,
                run_at_least: 4,
            }),
        };
        // High before the event (ignored); after it the rotation starts at tick 6, the UDE
        // reaches 0.2 on tick 7 and has fallen below it when the rotation ends after tick 10.
        let ude = [
            0.5, 0.5, 0.0, 0.0, 0.0, 0.1, 0.1, 0.3, 0.4, 0.3, 0.25, 0.1, 0.0, 0.0,
        ];
        let actions = [2, 2, 0, 0, 0, 0, 2, 2, 2, 2, 2, 0, 0, 0];
        let (m, result) = action_event(&c, &actions, &ude);
        let w = m.while_above.unwrap();
        assert_eq!(
            (w.reached, w.run_from, w.run_ticks, w.ude_after_run),
            (Some(3), Some(2), 5, Some(0.1))
        );
        assert_eq!(result.len(), 1);
        assert!(result[0].passed, "{result:?}");
        // A rotation that stops while the UDE is still high fails, and so does one too short,
        // or a UDE that never reaches the level.
        let stops = [2, 2, 0, 0, 0, 0, 2, 2, 2, 2, 0, 0, 0, 0];
        assert!(!action_event(&c, &stops, &ude).1[0].passed);
        let short = [2, 2, 0, 0, 0, 0, 0, 2, 2, 0, 0, 0, 0, 0];
        assert!(!action_event(&c, &short, &ude).1[0].passed);
        let low = [0.0; 14];
        let (m, result) = action_event(&c, &actions, &low);
        assert_eq!(m.while_above.unwrap().reached, None);
        assert!(!result[0].passed);
    }
}

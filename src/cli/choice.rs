//! Arguments with a fixed set of values ([`ValueEnum`]s) whose refusal reads like the
//! command's other bad-input messages: "unknown view `side`: choose `top`, `chase` or
//! `camera`". The help still lists the values, as clap's own parser does.

use std::ffi::OsStr;

use clap::ValueEnum;
use clap::builder::{EnumValueParser, PossibleValue, TypedValueParser};
use clap::error::{Error, ErrorKind};

/// The value parser of a [`ValueEnum`] argument that refuses an unknown value by naming `what`
/// it is and the values allowed.
pub fn choice<E: ValueEnum + Clone + Send + Sync + 'static>(what: &'static str) -> Choice<E> {
    Choice {
        what,
        values: EnumValueParser::new(),
    }
}

/// See [`choice`].
#[derive(Clone)]
pub struct Choice<E: ValueEnum + Clone + Send + Sync + 'static> {
    what: &'static str,
    values: EnumValueParser<E>,
}

impl<E: ValueEnum + Clone + Send + Sync + 'static> TypedValueParser for Choice<E> {
    type Value = E;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<E, Error> {
        self.values.parse_ref(cmd, arg, value).map_err(|_| {
            let allowed: Vec<String> = E::value_variants()
                .iter()
                .filter_map(ValueEnum::to_possible_value)
                .filter(|v| !v.is_hide_set())
                .map(|v| format!("`{}`", v.get_name()))
                .collect();
            let allowed = match allowed.split_last() {
                Some((last, [])) => last.clone(),
                Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
                None => String::new(),
            };
            let message = format!(
                "unknown {} `{}`: choose {allowed}\n",
                self.what,
                value.to_string_lossy()
            );
            Error::raw(ErrorKind::InvalidValue, message).with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        self.values.possible_values()
    }
}

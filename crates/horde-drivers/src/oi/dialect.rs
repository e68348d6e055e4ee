//! The two Open Interfaces this codec speaks: the iRobot Create OI (2006) and the Create 2 /
//! Roomba 600 OI (2015), which reuses some Create opcodes with other meanings (135 is Cover on
//! a Create and Clean on a Create 2, for example).

use serde::{Deserialize, Serialize};

/// Which robot's Open Interface a byte stream follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dialect {
    /// The iRobot Create (Open Interface specification, 2006): sensor packets 7–42, groups 0–6.
    Create,
    /// The iRobot Create 2 / Roomba 600 (Open Interface specification, 2015): sensor packets
    /// 7–58, groups 0–6 and 100, 101, 106, 107.
    Create2,
}

impl Dialect {
    /// Both dialects, Create first.
    pub const ALL: [Dialect; 2] = [Dialect::Create, Dialect::Create2];
}

impl std::fmt::Display for Dialect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Dialect::Create => "Create",
            Dialect::Create2 => "Create 2",
        })
    }
}

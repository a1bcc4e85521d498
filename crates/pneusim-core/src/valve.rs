//! Ideal proportional 5/3 valve: commands and the opening of its four flow paths (MODEL.md §3).

/// What a port of the valve connects its chamber to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortConnection {
    /// Supply path fully open, exhaust path closed.
    Supply,
    /// Exhaust path fully open, supply path closed.
    Exhaust,
    /// Both paths closed.
    Closed,
}

impl PortConnection {
    /// Every connection, with its scenario-file name.
    pub const ALL: [(PortConnection, &'static str); 3] = [
        (PortConnection::Supply, "supply"),
        (PortConnection::Exhaust, "exhaust"),
        (PortConnection::Closed, "closed"),
    ];

    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            PortConnection::Supply => "supply",
            PortConnection::Exhaust => "exhaust",
            PortConnection::Closed => "closed",
        }
    }

    /// (supply, exhaust) opening fractions of this connection.
    fn openings(self) -> (f64, f64) {
        match self {
            PortConnection::Supply => (1.0, 0.0),
            PortConnection::Exhaust => (0.0, 1.0),
            PortConnection::Closed => (0.0, 0.0),
        }
    }
}

/// A valve command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ValveCommand {
    /// Spool command u ∈ [−1, 1]: 0 closed centre, +1 full extend (1 → supply, 2 → exhaust).
    Spool(f64),
    /// Explicit port connections; a port given as `None` keeps its current openings.
    Ports { port_1: Option<PortConnection>, port_2: Option<PortConnection> },
}

impl ValveCommand {
    /// Allowed spool commands, as named in errors.
    pub const SPOOL_ALLOWED: &'static str = "a spool command in [-1, 1]";

    /// Whether the command is allowed: a spool command must be finite and in [−1, 1].
    pub fn is_valid(&self) -> bool {
        match *self {
            ValveCommand::Spool(u) => u.is_finite() && (-1.0..=1.0).contains(&u),
            ValveCommand::Ports { .. } => true,
        }
    }
}

/// Opening fractions s ∈ [0, 1] of the four flow paths; the area of a path is s·a_max.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Openings {
    /// Supply → chamber 1.
    pub supply_1: f64,
    /// Chamber 1 → exhaust.
    pub exhaust_1: f64,
    /// Supply → chamber 2.
    pub supply_2: f64,
    /// Chamber 2 → exhaust.
    pub exhaust_2: f64,
}

impl Openings {
    /// All paths closed: the valve before its first command.
    pub const CLOSED: Openings = Openings { supply_1: 0.0, exhaust_1: 0.0, supply_2: 0.0, exhaust_2: 0.0 };

    /// The openings after `command`.
    ///
    /// Spool u: s_s1 = max(u, 0), s_e1 = max(−u, 0), s_s2 = max(−u, 0), s_e2 = max(u, 0).
    /// Port connections replace the openings of the ports they name only.
    pub fn after(self, command: &ValveCommand) -> Openings {
        match *command {
            ValveCommand::Spool(u) => {
                let (pos, neg) = (u.max(0.0), (-u).max(0.0));
                Openings { supply_1: pos, exhaust_1: neg, supply_2: neg, exhaust_2: pos }
            }
            ValveCommand::Ports { port_1, port_2 } => {
                let mut o = self;
                if let Some(c) = port_1 {
                    (o.supply_1, o.exhaust_1) = c.openings();
                }
                if let Some(c) = port_2 {
                    (o.supply_2, o.exhaust_2) = c.openings();
                }
                o
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spool_sign_selects_direction() {
        let o = Openings::CLOSED.after(&ValveCommand::Spool(0.4));
        assert_eq!(o, Openings { supply_1: 0.4, exhaust_1: 0.0, supply_2: 0.0, exhaust_2: 0.4 });
        let o = Openings::CLOSED.after(&ValveCommand::Spool(-1.0));
        assert_eq!(o, Openings { supply_1: 0.0, exhaust_1: 1.0, supply_2: 1.0, exhaust_2: 0.0 });
        assert_eq!(Openings::CLOSED.after(&ValveCommand::Spool(0.0)), Openings::CLOSED);
    }

    #[test]
    fn port_command_keeps_unnamed_port() {
        let start = Openings::CLOSED.after(&ValveCommand::Spool(1.0));
        let o = start.after(&ValveCommand::Ports { port_1: None, port_2: Some(PortConnection::Supply) });
        assert_eq!(o, Openings { supply_1: 1.0, exhaust_1: 0.0, supply_2: 1.0, exhaust_2: 0.0 });
        let o = o.after(&ValveCommand::Ports { port_1: Some(PortConnection::Closed), port_2: None });
        assert_eq!(o, Openings { supply_1: 0.0, exhaust_1: 0.0, supply_2: 1.0, exhaust_2: 0.0 });
    }
}

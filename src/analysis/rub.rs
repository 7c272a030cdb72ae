//! The rub regime and the whirl direction of a motion, from its contact statistics
//! ([`crate::analysis::contact::ContactStats`]) — the rub literature's regimes (Muszynska, Childs,
//! Black) and machinery diagnostics' forward/backward precession (COMSOL's directivity index).
//!
//! Regime, over a window of forcing periods:
//!
//! * `no-contact`: r ≤ 1 throughout;
//! * `partial-rub`: contact intervals with free flight between (intermittent impacts);
//! * `full-annular-rub`: in contact throughout while the centre goes round the stator (at least
//!   half a net revolution in the window: a period-k orbit's net turns per cycle are whole);
//! * `resting-contact`: in contact throughout without going round — the paper's low speeds,
//!   where gravity (g′ > 1) presses the rotor into the stator and it rocks on one patch of it.
//!
//! Whirl: where the centre goes round (full annular rub), the sense of its net rotation θ; else the
//! precession of the orbit about its own centre, from two directivity indices in [−1, 1]: its 1×
//! component's d₁ = (|F| − |B|)/(|F| + |B|) (COMSOL's index; an ellipse of half-axes a ≥ b run
//! forward has b/a) and the whole orbit's d_o (its angular momentum about its centre, normalised;
//! every frequency counts). `forward` where d₁ ≥ [`DIRECTIVITY_THRESHOLD`] and d_o > 0 (the
//! orbit as a whole turns the same way), `backward` the mirror image, `mixed` otherwise: a
//! nearly straight-line orbit (an ellipse flatter than 1 : 5), broadband motion whose 1× part is
//! a near line, or the two indices disagreeing — and, going round, where the rotation and the
//! precession disagree.

use serde::Serialize;

/// |d₁| below which the 1× precession counts as neither forward nor backward: an ellipse flatter
/// than 1 : 5 is nearly a line. On the paper's sweeps the forward orbits above ω = 3.5 have
/// d₁ = 0.25–0.67, the low-speed and chaotic motions |d₁| < 0.1.
pub const DIRECTIVITY_THRESHOLD: f64 = 0.2;

/// How the rotor touches the stator over a window (see the module's definitions).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RubRegime {
    #[default]
    NoContact,
    PartialRub,
    FullAnnularRub,
    RestingContact,
}

impl RubRegime {
    pub const ALL: [RubRegime; 4] = [
        RubRegime::NoContact,
        RubRegime::PartialRub,
        RubRegime::FullAnnularRub,
        RubRegime::RestingContact,
    ];

    /// The name in CSV and JSON.
    pub const fn name(self) -> &'static str {
        match self {
            RubRegime::NoContact => "no-contact",
            RubRegime::PartialRub => "partial-rub",
            RubRegime::FullAnnularRub => "full-annular-rub",
            RubRegime::RestingContact => "resting-contact",
        }
    }

    /// Words for a status line: "full annular rub".
    pub const fn words(self) -> &'static str {
        match self {
            RubRegime::NoContact => "no contact",
            RubRegime::PartialRub => "partial rub",
            RubRegime::FullAnnularRub => "full annular rub",
            RubRegime::RestingContact => "resting contact",
        }
    }

    /// One letter for maps and bands drawn without colour.
    pub const fn letter(self) -> char {
        match self {
            RubRegime::NoContact => 'N',
            RubRegime::PartialRub => 'P',
            RubRegime::FullAnnularRub => 'F',
            RubRegime::RestingContact => 'R',
        }
    }

    /// [`RubRegime::letter`] as a string.
    pub const fn letter_str(self) -> &'static str {
        match self {
            RubRegime::NoContact => "N",
            RubRegime::PartialRub => "P",
            RubRegime::FullAnnularRub => "F",
            RubRegime::RestingContact => "R",
        }
    }
}

/// The sense of the whirl (see the module's definitions).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Whirl {
    Forward,
    Backward,
    #[default]
    Mixed,
}

impl Whirl {
    pub const ALL: [Whirl; 3] = [Whirl::Forward, Whirl::Backward, Whirl::Mixed];

    /// The name in CSV, JSON and the status line.
    pub const fn name(self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::Mixed => "mixed",
        }
    }

    /// One letter for maps drawn without colour.
    pub const fn letter(self) -> char {
        match self {
            Whirl::Forward => 'f',
            Whirl::Backward => 'b',
            Whirl::Mixed => 'm',
        }
    }
}

/// Consecutive sweep steps with the same regime and whirl, covering ω ∈ [`from`, `to`]: from
/// half a grid step before the first to half a step after the last.
///
/// [`from`]: RegimeRun::from
/// [`to`]: RegimeRun::to
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegimeRun {
    pub from: f64,
    pub to: f64,
    pub regime: RubRegime,
    pub whirl: Whirl,
}

impl RegimeRun {
    /// Whether the run whirls backward (flagged wherever it is drawn).
    pub fn backward(&self) -> bool {
        self.whirl == Whirl::Backward
    }
}

/// The regime of a window with `contact_fraction` of its time in contact, `entries` entries
/// into contact, `revolutions` net turns of the centre about the stator's, and whether it ended
/// in contact.
pub fn classify_regime(
    contact_fraction: f64,
    entries: u64,
    revolutions: f64,
    ends_in_contact: bool,
) -> RubRegime {
    if contact_fraction <= 0.0 {
        RubRegime::NoContact
    } else if entries == 0 && ends_in_contact {
        if revolutions.abs() >= 0.5 {
            RubRegime::FullAnnularRub
        } else {
            RubRegime::RestingContact
        }
    } else {
        RubRegime::PartialRub
    }
}

/// The whirl of a window in `regime` whose centre turns `revolutions` times about the stator's,
/// with 1× directivity `directivity_1x` and orbit directivity `orbit` (see the module's rules).
pub fn classify_whirl(
    regime: RubRegime,
    revolutions: f64,
    directivity_1x: Option<f64>,
    orbit: Option<f64>,
) -> Whirl {
    let t = DIRECTIVITY_THRESHOLD;
    let precession = match (directivity_1x, orbit) {
        (Some(d1), Some(d)) if d1 >= t && d > 0.0 => Whirl::Forward,
        (Some(d1), Some(d)) if d1 <= -t && d < 0.0 => Whirl::Backward,
        _ => Whirl::Mixed,
    };
    if regime != RubRegime::FullAnnularRub {
        return precession;
    }
    let rotation = if revolutions > 0.0 {
        Whirl::Forward
    } else {
        Whirl::Backward
    };
    if precession == Whirl::Mixed || precession == rotation {
        rotation
    } else {
        Whirl::Mixed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regimes_follow_contact_entries_and_turns() {
        assert_eq!(classify_regime(0.0, 0, 3.0, false), RubRegime::NoContact);
        assert_eq!(classify_regime(0.3, 2, 0.0, false), RubRegime::PartialRub);
        // In contact throughout, going round once a period or not at all.
        assert_eq!(
            classify_regime(1.0, 0, 1.0, true),
            RubRegime::FullAnnularRub
        );
        assert_eq!(
            classify_regime(1.0, 0, -7.0, true),
            RubRegime::FullAnnularRub
        );
        assert_eq!(
            classify_regime(1.0, 0, 0.01, true),
            RubRegime::RestingContact
        );
        // A window that enters contact once and stays is not "throughout".
        assert_eq!(classify_regime(0.9, 1, 2.0, true), RubRegime::PartialRub);
    }

    #[test]
    fn whirl_is_the_rotation_when_going_round_else_the_precession() {
        let full = RubRegime::FullAnnularRub;
        assert_eq!(
            classify_whirl(full, -3.0, Some(-0.9), Some(-1.0)),
            Whirl::Backward
        );
        assert_eq!(
            classify_whirl(full, -3.0, Some(0.02), None),
            Whirl::Backward
        );
        assert_eq!(
            classify_whirl(full, 1.0, Some(-0.8), Some(-0.9)),
            Whirl::Mixed
        );
        let partial = RubRegime::PartialRub;
        assert_eq!(
            classify_whirl(partial, 0.0, Some(0.27), Some(0.5)),
            Whirl::Forward
        );
        assert_eq!(
            classify_whirl(partial, 0.0, Some(0.52), Some(0.09)),
            Whirl::Forward
        );
        assert_eq!(
            classify_whirl(partial, 0.0, Some(-0.5), Some(-0.6)),
            Whirl::Backward
        );
        // A near line, or the two indices disagreeing.
        assert_eq!(
            classify_whirl(partial, 0.0, Some(0.15), Some(0.3)),
            Whirl::Mixed
        );
        assert_eq!(
            classify_whirl(partial, 0.0, Some(-0.06), Some(-0.12)),
            Whirl::Mixed
        );
        assert_eq!(
            classify_whirl(partial, 0.0, Some(-0.3), Some(0.4)),
            Whirl::Mixed
        );
        assert_eq!(classify_whirl(partial, 0.0, Some(0.3), None), Whirl::Mixed);
        assert_eq!(classify_whirl(partial, 0.0, None, None), Whirl::Mixed);
    }
}

//! A 2-D slice of the stroboscopic section at forcing phase 0: two of the four state
//! coordinates (x, y, ẋ, ẏ) on a grid, the other two fixed. Cell (i, j) starts at
//! z_ij with z[cx] = x_i, z[cy] = y_j and the rest from `at`, where
//! x_i = from + (to − from) i/(n − 1) (the atlas's grid formula).

use serde::{Deserialize, Serialize};

use crate::model::State;

/// The largest count of an axis of a basin slice (the grid is at most 2001 × 2001).
pub const MAX_SLICE_COUNT: usize = 2001;

/// The largest |value| of a slice coordinate: far beyond any motion of the rotor, small enough
/// that a period from it is integrated within its work budget.
pub const MAX_SLICE_MAGNITUDE: f64 = 1e4;

/// A coordinate of the stroboscopic section.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coord {
    X,
    Y,
    Xdot,
    Ydot,
}

impl Coord {
    pub const ALL: [Coord; 4] = [Coord::X, Coord::Y, Coord::Xdot, Coord::Ydot];

    /// `x`, `y`, `xdot`, `ydot`: the flag's and the files' name.
    pub const fn name(self) -> &'static str {
        match self {
            Coord::X => "x",
            Coord::Y => "y",
            Coord::Xdot => "xdot",
            Coord::Ydot => "ydot",
        }
    }

    /// The index in the state [x, y, ẋ, ẏ].
    pub const fn index(self) -> usize {
        match self {
            Coord::X => 0,
            Coord::Y => 1,
            Coord::Xdot => 2,
            Coord::Ydot => 3,
        }
    }

    /// The coordinate named `name`.
    pub fn from_name(name: &str) -> Option<Coord> {
        Coord::ALL.into_iter().find(|c| c.name() == name)
    }
}

fn names() -> String {
    Coord::ALL.map(Coord::name).join(", ")
}

fn finite(flag: &str, what: &str, s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && v.abs() <= MAX_SLICE_MAGNITUDE)
        .ok_or_else(|| {
            format!(
                "{flag}: {what} must be a finite number of magnitude at most {MAX_SLICE_MAGNITUDE} (got `{}`)",
                s.trim()
            )
        })
}

/// One axis of a slice: `count` values of `coord` from `from` to `to`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SliceAxis {
    pub coord: Coord,
    pub from: f64,
    pub to: f64,
    pub count: usize,
}

impl SliceAxis {
    /// Parse `COORD=FROM:TO:COUNT`; `flag` names the option in the error.
    pub fn parse(flag: &str, spec: &str) -> Result<SliceAxis, String> {
        let form = format!(
            "{flag} must be COORD=FROM:TO:COUNT with COORD one of {}, e.g. x=-1.3:1.3:101 (got `{spec}`)",
            names()
        );
        let (name, range) = spec.split_once('=').ok_or_else(|| form.clone())?;
        let coord = Coord::from_name(name.trim()).ok_or_else(|| {
            format!(
                "{flag}: unknown coordinate `{}` (expected one of {})",
                name.trim(),
                names()
            )
        })?;
        let parts: Vec<&str> = range.split(':').collect();
        let [from, to, count] = parts[..] else {
            return Err(form);
        };
        let count = count
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (2..=MAX_SLICE_COUNT).contains(n))
            .ok_or_else(|| {
                format!(
                    "{flag}: COUNT must be a whole number in 2..={MAX_SLICE_COUNT} (got `{}`)",
                    count.trim()
                )
            })?;
        let axis = SliceAxis {
            coord,
            from: finite(flag, "FROM", from)?,
            to: finite(flag, "TO", to)?,
            count,
        };
        if axis.from >= axis.to {
            return Err(format!(
                "{flag}: FROM must be below TO (got {}:{}): the range is empty or reversed",
                axis.from, axis.to
            ));
        }
        Ok(axis)
    }

    /// The i-th value.
    pub fn value_at(&self, i: usize) -> f64 {
        self.from + (self.to - self.from) * i as f64 / (self.count - 1) as f64
    }

    /// The spacing of the grid.
    pub fn step(&self) -> f64 {
        (self.to - self.from) / (self.count - 1) as f64
    }

    /// `COORD=FROM:TO:COUNT`, as parsed.
    pub fn spec(&self) -> String {
        format!(
            "{}={}:{}:{}",
            self.coord.name(),
            self.from,
            self.to,
            self.count
        )
    }
}

/// A slice: the two axes and the state the other two coordinates are taken from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Slice {
    pub x: SliceAxis,
    pub y: SliceAxis,
    /// The state of the coordinates that are not axes (the axes' entries are ignored).
    pub at: State,
}

impl Default for Slice {
    /// x, y ∈ [−1.3, 1.3] at 101 × 101, at rest (ẋ = ẏ = 0): the clearance circle and a
    /// margin inside the stator.
    fn default() -> Self {
        let axis = |coord| SliceAxis {
            coord,
            from: -1.3,
            to: 1.3,
            count: 101,
        };
        Slice {
            x: axis(Coord::X),
            y: axis(Coord::Y),
            at: [0.0; 4],
        }
    }
}

impl Slice {
    /// Check that the axes are two different coordinates and that `at` gives no value (other
    /// than 0) to an axis's coordinate: it would be ignored.
    pub fn validate(&self) -> Result<(), String> {
        if self.x.coord == self.y.coord {
            return Err(format!(
                "--x and --y are both `{}`: a slice needs two different coordinates",
                self.x.coord.name()
            ));
        }
        for (axis, flag) in [(&self.x, "--x"), (&self.y, "--y")] {
            if self.at[axis.coord.index()] != 0.0 {
                return Err(format!(
                    "--at: `{}` is the slice's {flag} axis, whose values come from {flag}; leave it out of --at",
                    axis.coord.name()
                ));
            }
        }
        if !self
            .at
            .iter()
            .all(|v| v.is_finite() && v.abs() <= MAX_SLICE_MAGNITUDE)
        {
            return Err(format!(
                "--at: every value must be finite, of magnitude at most {MAX_SLICE_MAGNITUDE}"
            ));
        }
        Ok(())
    }

    /// Parse `--at COORD=V,COORD=V` into the fixed state (unnamed coordinates 0).
    pub fn parse_at(spec: &str) -> Result<State, String> {
        let mut at = [0.0; 4];
        let mut seen = [false; 4];
        for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
            let (name, value) = part.split_once('=').ok_or_else(|| {
                format!(
                    "--at must be COORD=VALUE[,COORD=VALUE…], e.g. xdot=0,ydot=0 (got `{spec}`)"
                )
            })?;
            let coord = Coord::from_name(name.trim()).ok_or_else(|| {
                format!(
                    "--at: unknown coordinate `{}` (expected one of {})",
                    name.trim(),
                    names()
                )
            })?;
            if std::mem::replace(&mut seen[coord.index()], true) {
                return Err(format!("--at: `{}` is given twice", coord.name()));
            }
            at[coord.index()] = finite("--at", coord.name(), value)?;
        }
        Ok(at)
    }

    /// The number of cells.
    pub fn cells(&self) -> usize {
        self.x.count * self.y.count
    }

    /// The initial condition of cell (i, j): z[x] = x_i, z[y] = y_j, the rest from `at`.
    pub fn initial_state(&self, i: usize, j: usize) -> State {
        self.state_at(self.x.value_at(i), self.y.value_at(j))
    }

    /// The state with the axes' coordinates at (u, v), the rest from `at`.
    pub fn state_at(&self, u: f64, v: f64) -> State {
        let mut z = self.at;
        z[self.x.coord.index()] = u;
        z[self.y.coord.index()] = v;
        z
    }

    /// A state's position in the slice's plane, (z[x], z[y]).
    pub fn project(&self, z: &State) -> (f64, f64) {
        (z[self.x.coord.index()], z[self.y.coord.index()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slice_axis_parses_and_names_its_errors() {
        let a = SliceAxis::parse("--x", "xdot=-2:2:5").unwrap();
        assert_eq!(a.coord, Coord::Xdot);
        assert_eq!(
            (a.value_at(0), a.value_at(2), a.value_at(4)),
            (-2.0, 0.0, 2.0)
        );
        for (spec, needle) in [
            ("r=0:1:3", "unknown coordinate `r`"),
            ("x=1:0:3", "FROM must be below TO"),
            ("x=0:1:1", "COUNT must be"),
            ("x=0:nan:3", "finite"),
            ("x=0:1e300:3", "magnitude"),
            ("x0:1:3", "COORD=FROM:TO:COUNT"),
        ] {
            let e = SliceAxis::parse("--x", spec).unwrap_err();
            assert!(e.contains(needle) && e.starts_with("--x"), "{spec}: {e}");
        }
    }

    #[test]
    fn the_initial_state_puts_the_axes_into_the_fixed_state() {
        let slice = Slice {
            x: SliceAxis::parse("--x", "ydot=0:1:3").unwrap(),
            y: SliceAxis::parse("--y", "x=-1:1:3").unwrap(),
            at: Slice::parse_at("y=0.5,xdot=2").unwrap(),
        };
        slice.validate().unwrap();
        assert_eq!(slice.initial_state(1, 2), [1.0, 0.5, 2.0, 0.5]);
        assert_eq!(slice.project(&[1.0, 0.5, 2.0, 0.5]), (0.5, 1.0));
        assert!(Slice::parse_at("x=1,x=2").unwrap_err().contains("twice"));
        assert!(Slice::parse_at("q=1").unwrap_err().contains("unknown"));
        let same = Slice {
            y: slice.x,
            ..slice
        };
        assert!(same.validate().unwrap_err().contains("both `ydot`"));
        let on_axis = Slice {
            at: Slice::parse_at("x=0.5").unwrap(),
            ..slice
        };
        assert!(
            on_axis
                .validate()
                .unwrap_err()
                .contains("`x` is the slice's --y axis")
        );
    }
}

//! `e` in the explorer: the data on screen as CSV files (and the preset as TOML) in a new folder.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::app::App;

/// `./rubscope-export-YYYYMMDD-HHMMSS` (UTC), with `-2`, `-3`, … if that exists already.
pub fn default_dir() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let base = format!("rubscope-export-{}", utc_stamp(secs));
    let mut dir = PathBuf::from(&base);
    let mut n = 2;
    while dir.exists() {
        dir = PathBuf::from(format!("{base}-{n}"));
        n += 1;
    }
    dir
}

/// `YYYYMMDD-HHMMSS` for seconds since the Unix epoch (proleptic Gregorian calendar).
pub fn utc_stamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Write every dataset the explorer holds into `dir` (created); returns the files written.
pub fn export(app: &App, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let mut write = |name: &str, text: String| -> std::io::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text)?;
        files.push(path);
        Ok(())
    };
    let level = app.level();
    let mut csv = String::from("direction,omega,r,rdot\n");
    for branch in &level.branches {
        for step in branch.steps.iter().flatten() {
            for (r, rdot) in &step.points {
                let _ = writeln!(csv, "{},{},{r},{rdot}", branch.direction, step.omega);
            }
        }
    }
    write("bifurcation.csv", csv)?;
    let mut csv = String::from("omega,k,k_min,k_q1,k_q3,k_max\n");
    for p in level.k_omega.iter().flatten() {
        let s = p.summary;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            p.omega, p.k, s[0], s[1], s[3], s[4]
        );
    }
    write("k_omega.csv", csv)?;
    let a = &app.analysis;
    if let Some(o) = &a.orbit {
        let mut csv = String::from("r,rdot,x,y\n");
        for ((r, rdot), (x, y)) in o.phase.iter().zip(&o.xy) {
            let _ = writeln!(csv, "{r},{rdot},{x},{y}");
        }
        write("orbit.csv", csv)?;
        let mut csv = String::from("r,rdot\n");
        for (r, rdot) in &o.poincare {
            let _ = writeln!(csv, "{r},{rdot}");
        }
        write("poincare.csv", csv)?;
    }
    if let Some(s) = &a.spectrum {
        let mut csv = String::from("freq_over_omega,amplitude\n");
        for (f, amp) in &s.points {
            let _ = writeln!(csv, "{f},{amp}");
        }
        write("spectrum.csv", csv)?;
    }
    if let Some(z) = &a.zero_one {
        let mut csv = String::from("p,q\n");
        for (p, q) in &z.pq {
            let _ = writeln!(csv, "{p},{q}");
        }
        write("zero_one_pq.csv", csv)?;
        let mut csv = String::from("n,mc\n");
        for (n, m) in &z.mc {
            let _ = writeln!(csv, "{n},{m}");
        }
        write("zero_one_mc.csv", csv)?;
    }
    let mut preset = app.preset.clone();
    preset.sweep = level.grid;
    write("preset.toml", preset.to_toml())?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamps_are_calendar_dates() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        assert_eq!(utc_stamp(951_782_400), "20000229-000000"); // a leap day
        assert_eq!(utc_stamp(1_797_171_845), "20261213-142405");
    }
}

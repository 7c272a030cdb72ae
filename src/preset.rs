//! Presets: TOML files ↔ [`Preset`], the built-in presets compiled into the binary, the user's
//! preset folder, `--set key=value` overrides and validation with errors that name the key.
//!
//! ```toml
//! name = "paper"
//! description = "…"
//! [model]       # u, zeta, g, mu, omega_s, gamma, omega
//! [sweep]       # from, to, steps, transient_periods, record_periods, settle_tolerance,
//!               # recording
//! [integrator]  # method, rtol, atol, steps_per_period
//! [zero_one]    # samples, n_cut, c_count, c_range, seed, transient_periods
//! ```
//! Missing keys take the paper's defaults; unknown keys and wrong types are errors.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::analysis::atlas::{Atlas, AtlasGrid};
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::point_analysis::PointSettings;
use crate::analysis::sweep::{Direction, SweepSettings};
use crate::analysis::zero_one::settings::ZeroOneSettings;
use crate::model::{Params, SettingError};
use crate::simulate::IntegratorSettings;

/// The largest preset file read.
pub const MAX_PRESET_BYTES: u64 = 1 << 20;

/// Open `path` for reading only if it is a regular file of at most `max_bytes` bytes: never a
/// FIFO (whose open or read would block), a device (/dev/zero would never end) or a folder. The
/// file is opened without blocking and checked on the open handle, so it cannot be swapped in
/// between. The error says which of these it is.
pub fn open_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<std::fs::File> {
    use std::io::{Error, ErrorKind};
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, a socket or a device)"
        };
        return Err(Error::new(ErrorKind::InvalidInput, what));
    }
    if meta.len() > max_bytes {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!(
                "the file has {} bytes, more than the {max_bytes} read",
                meta.len()
            ),
        ));
    }
    Ok(file)
}

/// The text of a regular file of at most `max_bytes` (see [`open_regular_file`]).
pub fn read_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    use std::io::Read;
    let file = open_regular_file(path, max_bytes)?;
    let mut text = String::new();
    // The size was checked, but the file may grow while it is read.
    file.take(max_bytes + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max_bytes {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("the file grew beyond the {max_bytes} bytes read"),
        ));
    }
    Ok(text)
}

/// Everything a run needs: the model, the sweep, the integrator and the 0-1 test settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Preset {
    /// Short name (the file stem for user presets).
    pub name: String,
    /// One line saying what the preset shows.
    pub description: String,
    pub model: Params,
    pub sweep: SweepSettings,
    pub integrator: IntegratorSettings,
    pub zero_one: ZeroOneSettings,
}

impl Default for Preset {
    fn default() -> Self {
        Preset {
            name: "paper".into(),
            description: "Litak & Sawicki's parameters, sweep ω 2 → 6.5".into(),
            model: Params::PAPER,
            sweep: SweepSettings::default(),
            integrator: IntegratorSettings::default(),
            zero_one: ZeroOneSettings::default(),
        }
    }
}

/// The atlas built from a preset (the core's [`Atlas`] takes its parts; this adapter sits on top).
impl Atlas {
    /// The atlas of `grid` with `preset`'s model, integrator, sweep settings (transient, record
    /// periods, settle tolerance) and 0-1 settings — what `rubscope atlas` and the explorer's
    /// atlas both compute, so the same grid gives the same cells.
    pub fn of_preset(
        preset: &Preset,
        grid: AtlasGrid,
        direction: Direction,
        lyapunov: Option<LyapunovSettings>,
        zero_one: bool,
    ) -> Atlas {
        Atlas {
            params: preset.model,
            integrator: preset.integrator,
            sweep: preset.sweep,
            grid,
            direction,
            lyapunov,
            zero_one: zero_one.then_some(preset.zero_one),
            analysis_transient: preset.zero_one.transient_periods,
        }
    }
}

/// A preset's sections as the one-ω analysis takes them.
impl From<&Preset> for PointSettings {
    fn from(preset: &Preset) -> PointSettings {
        PointSettings {
            model: preset.model,
            integrator: preset.integrator,
            sweep: preset.sweep,
            zero_one: preset.zero_one,
        }
    }
}

/// A preset that could not be read, parsed, overridden or validated. The message is one line and
/// names the file, the line and the key where it can.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PresetError(pub String);

impl fmt::Display for PresetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PresetError {}

/// The built-in presets, compiled in: (name, TOML source).
pub const BUILTIN: &[(&str, &str)] = &[
    ("paper", include_str!("../presets/paper.toml")),
    ("omega-3.6", include_str!("../presets/omega-3.6.toml")),
    ("omega-4.5", include_str!("../presets/omega-4.5.toml")),
    ("omega-5.5", include_str!("../presets/omega-5.5.toml")),
];

/// Where a preset came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// Compiled into the binary.
    Builtin,
    /// A file (a user preset or a path given on the command line).
    File(PathBuf),
}

impl Preset {
    /// Parse TOML; `origin` names the source in error messages (a path or `built-in preset x`).
    pub fn from_toml(text: &str, origin: &str) -> Result<Preset, PresetError> {
        let preset: Preset = toml::from_str(text).map_err(|e| {
            let (line, key) = e
                .span()
                .map(|span| describe_span(text, span.start))
                .unwrap_or((0, None));
            let message = e.message().trim().replace('\n', " ");
            let at = if line > 0 {
                format!("{origin}:{line}")
            } else {
                origin.to_string()
            };
            match key {
                Some(key) => {
                    let bare =
                        format!("unknown field `{}`", key.rsplit('.').next().unwrap_or(&key));
                    match message.strip_prefix(&bare) {
                        Some(rest) => PresetError(format!("{at}: unknown key `{key}`{rest}")),
                        None => PresetError(format!("{at}: {key}: {message}")),
                    }
                }
                None => PresetError(format!(
                    "{at}: {}",
                    message.replacen("unknown field", "unknown section or key", 1)
                )),
            }
        })?;
        preset
            .validate()
            .map_err(|e| match find_key_line(text, e.section, e.key) {
                Some(line) => PresetError(format!("{origin}:{line}: {e}")),
                None => PresetError(format!("{origin}: {e}")),
            })?;
        Ok(preset)
    }

    /// The preset as TOML (round-trips through [`Preset::from_toml`]).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise preset: {e}\n"))
    }

    /// Check every section; the error names the section and key at fault.
    pub fn validate(&self) -> Result<(), SettingError> {
        self.model.validate()?;
        self.sweep.validate()?;
        self.integrator.validate()?;
        self.zero_one.validate()
    }

    /// Apply `key=value` overrides: `section.key=value`, or the bare key where it is unique
    /// (`mu=0.3`). Values are TOML values; a bare word is taken as a string (`method=rk4`).
    pub fn apply_overrides<S: AsRef<str>>(&mut self, sets: &[S]) -> Result<(), PresetError> {
        if sets.is_empty() {
            return Ok(());
        }
        let mut table = toml::Table::try_from(&*self)
            .map_err(|e| PresetError(format!("cannot apply --set: {e}")))?;
        for set in sets {
            let set = set.as_ref();
            let err = |m: String| PresetError(format!("--set {set}: {m}"));
            let (key, value) = set
                .split_once('=')
                .ok_or_else(|| err("expected key=value".into()))?;
            let (key, value) = (key.trim(), value.trim());
            let (section, name) = resolve_key(&table, key).map_err(err)?;
            if value.parse::<i64>().is_err() && value.parse::<i128>().is_ok() {
                return Err(err(format!(
                    "{value} is out of range: integers must be in {}..={} (TOML's 64-bit integers)",
                    i64::MIN,
                    i64::MAX
                )));
            }
            let parsed = parse_value(value);
            let slot = match section {
                Some(section) => table
                    .get_mut(&section)
                    .and_then(|t| t.as_table_mut())
                    .and_then(|t| t.get_mut(&name)),
                None => table.get_mut(&name),
            }
            .ok_or_else(|| err(format!("unknown key `{key}`")))?;
            *slot = parsed;
            let probe: Result<Preset, _> = toml::Value::Table(table.clone()).try_into();
            if let Err(e) = probe {
                return Err(err(e.message().trim().replace('\n', " ")));
            }
        }
        let preset: Preset = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| PresetError(format!("--set: {}", e.message().trim())))?;
        preset
            .validate()
            .map_err(|m| PresetError(format!("--set: {m}")))?;
        *self = preset;
        Ok(())
    }

    /// A built-in preset by name.
    pub fn builtin(name: &str) -> Option<Preset> {
        BUILTIN.iter().find(|(n, _)| *n == name).map(|(n, text)| {
            Preset::from_toml(text, &format!("built-in preset {n}"))
                .unwrap_or_else(|e| panic!("built-in preset {n} is invalid: {e}"))
        })
    }

    /// Load a preset by built-in name, user-preset name, or path to a TOML file.
    pub fn load(spec: &str) -> Result<(Preset, Source), PresetError> {
        if let Some(p) = Preset::builtin(spec) {
            return Ok((p, Source::Builtin));
        }
        let looks_like_path = spec.contains('/') || spec.ends_with(".toml");
        let path = if looks_like_path {
            PathBuf::from(spec)
        } else {
            match user_preset_dir().map(|d| d.join(format!("{spec}.toml"))) {
                Some(p) if p.is_file() => p,
                _ => {
                    let names: Vec<String> = list_presets().into_iter().map(|e| e.name).collect();
                    return Err(PresetError(format!(
                        "unknown preset `{spec}` (available: {}; or give a path to a .toml file)",
                        names.join(", ")
                    )));
                }
            }
        };
        let p = Preset::from_file(&path)?;
        Ok((p, Source::File(path)))
    }

    /// Read and parse a TOML file; a missing `name` takes the file stem.
    pub fn from_file(path: &Path) -> Result<Preset, PresetError> {
        let shown = path.display().to_string();
        let text = read_regular_file(path, MAX_PRESET_BYTES)
            .map_err(|e| PresetError(format!("cannot read preset {shown}: {e}")))?;
        let mut p = Preset::from_toml(&text, &shown)?;
        if !text.lines().any(|l| l.trim_start().starts_with("name")) {
            p.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(p)
    }

    /// Save as `<dir>/<name>.toml`, creating the folder; returns the path written. The file is
    /// written beside the target and renamed into place, so a failure leaves an older preset of
    /// that name as it was.
    pub fn save_to(&self, dir: &Path) -> Result<PathBuf, PresetError> {
        std::fs::create_dir_all(dir)
            .map_err(|e| PresetError(format!("cannot create {}: {e}", dir.display())))?;
        let path = dir.join(format!("{}.toml", self.name));
        crate::io::write_regular(&path, self.to_toml().as_bytes())
            .map_err(|e| PresetError(format!("cannot write {}: {e}", path.display())))?;
        Ok(path)
    }
}

/// `$XDG_CONFIG_HOME/rubscope/presets`, else `~/.config/rubscope/presets`.
pub fn user_preset_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("rubscope").join("presets"))
}

/// One row of the preset list.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetEntry {
    pub name: String,
    pub description: String,
    pub source: Source,
    /// Why a user preset cannot be used, if it cannot.
    pub error: Option<String>,
}

/// The built-in presets followed by the user's (sorted by name; broken files are listed with
/// their error rather than hidden).
pub fn list_presets() -> Vec<PresetEntry> {
    let mut out: Vec<PresetEntry> = BUILTIN
        .iter()
        .filter_map(|(n, _)| Preset::builtin(n))
        .map(|p| PresetEntry {
            name: p.name,
            description: p.description,
            source: Source::Builtin,
            error: None,
        })
        .collect();
    let Some(dir) = user_preset_dir() else {
        return out;
    };
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return out;
    };
    let mut user: Vec<PresetEntry> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|path| {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            match Preset::from_file(&path) {
                Ok(p) => PresetEntry {
                    name: stem,
                    description: p.description,
                    source: Source::File(path),
                    error: None,
                },
                Err(e) => PresetEntry {
                    name: stem,
                    description: String::new(),
                    source: Source::File(path),
                    error: Some(e.0),
                },
            }
        })
        .filter(|e| !BUILTIN.iter().any(|(n, _)| *n == e.name))
        .collect();
    user.sort_by(|a, b| a.name.cmp(&b.name));
    out.extend(user);
    out
}

/// The 1-based line of a byte offset, and the dotted key defined on that line (if any).
fn describe_span(text: &str, offset: usize) -> (usize, Option<String>) {
    let offset = offset.min(text.len());
    let line_no = text[..offset].matches('\n').count() + 1;
    let line = text.lines().nth(line_no - 1).unwrap_or("");
    let key = line
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"').to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let section = text[..offset].lines().rev().find_map(|l| {
        let l = l.trim();
        (l.starts_with('[') && l.ends_with(']')).then(|| l[1..l.len() - 1].trim().to_string())
    });
    let key = match (section, key) {
        (Some(s), Some(k)) => Some(format!("{s}.{k}")),
        (None, k) => k,
        (Some(_), None) => None,
    };
    (line_no, key)
}

/// The 1-based line where `key` is set inside `[section]`.
fn find_key_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') && l.ends_with(']') {
            current = l[1..l.len() - 1].trim().to_string();
        } else if current == section
            && let Some((k, _)) = l.split_once('=')
            && k.trim() == key
        {
            return Some(i + 1);
        }
    }
    None
}

/// Resolve `section.key` or a bare key that is unique across sections.
fn resolve_key(table: &toml::Table, key: &str) -> Result<(Option<String>, String), String> {
    if let Some((section, name)) = key.split_once('.') {
        let known = table
            .get(section)
            .and_then(|t| t.as_table())
            .is_some_and(|t| t.contains_key(name));
        return if known {
            Ok((Some(section.into()), name.into()))
        } else {
            Err(format!("unknown key `{key}`"))
        };
    }
    if table.get(key).is_some_and(|v| !v.is_table()) {
        return Ok((None, key.into()));
    }
    let sections: Vec<&String> = table
        .iter()
        .filter(|(_, v)| v.as_table().is_some_and(|t| t.contains_key(key)))
        .map(|(s, _)| s)
        .collect();
    match sections.as_slice() {
        [one] => Ok((Some((*one).clone()), key.into())),
        [] => Err(format!("unknown key `{key}`")),
        many => Err(format!(
            "`{key}` is ambiguous; write one of {}",
            many.iter()
                .map(|s| format!("{s}.{key}"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// A TOML value, or the raw text as a string when it is not one (`rk4`, `gm2009`).
fn parse_value(value: &str) -> toml::Value {
    toml::Value::from_str(value)
        .ok()
        // Numbers TOML cannot spell (1e400 → inf) are still numbers: validation names them.
        .or_else(|| value.parse::<f64>().ok().map(toml::Value::Float))
        .unwrap_or_else(|| toml::Value::String(value.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::zero_one::CRange;

    #[test]
    fn every_builtin_parses_and_round_trips() {
        for (name, text) in BUILTIN {
            let p = Preset::from_toml(text, name).unwrap();
            assert_eq!(&p.name, name);
            assert!(!p.description.is_empty());
            let again = Preset::from_toml(&p.to_toml(), "round trip").unwrap();
            assert_eq!(p, again, "{name}");
        }
        assert_eq!(Preset::builtin("paper").unwrap().model, Params::PAPER);
        for (name, omega) in [("omega-3.6", 3.6), ("omega-4.5", 4.5), ("omega-5.5", 5.5)] {
            let p = Preset::builtin(name).unwrap();
            assert_eq!(p.model, Params::PAPER.with_omega(omega));
            assert_eq!(p.sweep, SweepSettings::default());
        }
    }

    #[test]
    fn missing_keys_take_the_paper_defaults() {
        let p = Preset::from_toml("[model]\nmu = 0.3\n", "t").unwrap();
        assert_eq!(p.model.mu, 0.3);
        assert_eq!(p.model.omega_s, 240.0);
        assert_eq!(p.sweep, SweepSettings::default());
        // An integer where a float is expected is fine.
        let p = Preset::from_toml("[model]\nomega = 4\n", "t").unwrap();
        assert_eq!(p.model.omega, 4.0);
    }

    #[test]
    fn errors_name_file_line_and_key() {
        let cases = [
            ("[model]\nfoo = 1\n", "f.toml:2", "foo"),
            ("[model]\nu = 0.1\nzeta = \"x\"\n", "f.toml:3", "model.zeta"),
            ("[sweep]\nsteps = -3\n", "f.toml:2", "sweep.steps"),
            ("[model]\nzeta = -1.0\n", "f.toml:2", "model.zeta"),
            ("[model]\nomega = 0.0\n", "f.toml:2", "model.omega"),
            ("[model]\ngamma = -0.5\n", "f.toml:2", "model.gamma"),
            ("[model]\nomega_s = -1\n", "f.toml:2", "model.omega_s"),
            ("[model]\nmu = -0.1\n", "f.toml:2", "model.mu"),
            ("[model]\nu = nan\n", "f.toml:2", "model.u"),
            ("[model]\ng = inf\n", "f.toml:2", "model.g"),
            ("[sweep]\nfrom = 5.0\nto = 3.0\n", "f.toml:2", "sweep.from"),
            ("[sweep]\nsteps = 0\n", "f.toml:2", "sweep.steps"),
            (
                "[sweep]\nrecord_periods = 0\n",
                "f.toml:2",
                "sweep.record_periods",
            ),
            ("[zero_one]\nn_cut = 0\n", "f.toml:2", "zero_one.n_cut"),
            (
                "[zero_one]\nc_range = \"wide\"\n",
                "f.toml:2",
                "zero_one.c_range",
            ),
            (
                "[integrator]\nmethod = \"euler\"\n",
                "f.toml:2",
                "integrator.method",
            ),
            ("[integrator]\nrtol = 0.0\n", "f.toml:2", "integrator.rtol"),
            ("[modle]\nu = 1\n", "f.toml:1", "modle"),
            ("[model\n", "f.toml:1", ""),
        ];
        for (text, at, key) in cases {
            let e = Preset::from_toml(text, "f.toml").unwrap_err().0;
            println!("{e}");
            assert!(e.starts_with(at), "{e:?} should start with {at}");
            assert!(e.contains(key), "{e:?} should name {key}");
            assert!(!e.contains('\n'), "one line: {e:?}");
        }
    }

    /// Every section reports a setting error as data; the line is found from (section, key),
    /// not from the message.
    #[test]
    fn validation_errors_are_typed_with_section_and_key() {
        let cases: [(&str, &str, &str); 5] = [
            ("[model]\nzeta = -1.0\n", "model", "zeta"),
            ("[sweep]\nfrom = 5.0\nto = 3.0\n", "sweep", "from"),
            ("[integrator]\nrtol = 0.5\n", "integrator", "rtol"),
            (
                "[zero_one]\nsamples = 100\nn_cut = 80\n",
                "zero_one",
                "samples",
            ),
            (
                "[zero_one]\nseed = 9223372036854775807\nc_count = 0\n",
                "zero_one",
                "c_count",
            ),
        ];
        for (text, section, key) in cases {
            let p: Preset = toml::from_str(text).unwrap();
            let e = p.validate().unwrap_err();
            assert_eq!((e.section, e.key), (section, key), "{text}");
            assert!(e.to_string().starts_with(&format!("{section}.{key} must ")));
            assert!(e.message_for("--flag").starts_with("--flag must "));
            let line = Preset::from_toml(text, "f").unwrap_err().0;
            let want = text.lines().position(|l| l.starts_with(key)).unwrap() + 1;
            assert!(line.starts_with(&format!("f:{want}: ")), "{line}");
        }
    }

    #[test]
    fn overrides_resolve_keys() {
        let mut p = Preset::default();
        p.apply_overrides(&[
            "mu=0.3",
            "sweep.transient_periods=50",
            "method=rk4",
            "omega=4",
        ])
        .unwrap();
        assert_eq!(p.model.mu, 0.3);
        assert_eq!(p.sweep.transient_periods, 50);
        assert_eq!(p.integrator.method, crate::integrate::Method::Rk4);
        assert_eq!(p.model.omega, 4.0);
        p.apply_overrides(&["c_range=gm2009"]).unwrap();
        assert_eq!(p.zero_one.c_range, CRange::Gm2009);
        let bad = [
            ("transient_periods=3", "ambiguous"),
            ("nope=1", "unknown key"),
            ("model.nope=1", "unknown key"),
            ("mu=abc", "--set mu=abc"),
            ("zeta=-1", "model.zeta"),
            ("mu", "key=value"),
            ("sweep.steps=2.5", "sweep.steps"),
        ];
        for (set, want) in bad {
            let mut p = Preset::default();
            let e = p.apply_overrides(&[set]).unwrap_err().0;
            println!("{e}");
            assert!(e.contains(want), "{e:?} should contain {want:?}");
            assert_eq!(p, Preset::default(), "a failed override changes nothing");
        }
    }
}

//! How a command fails: one line for stderr and an exit code ([`CliError`]), and the errors of
//! settings given by flags (which name the flag, not the preset key).

use rubscope::model::SettingError;

/// A failure of a command: one line for stderr and an exit code.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: u8,
}

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError {
            message: e.to_string(),
            code: 1,
        }
    }
}

pub type CliResult<T = ()> = Result<T, CliError>;

/// A usage error (exit 2): the command line asked for something it cannot have.
pub fn usage(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 2,
    }
}

pub fn fail<T>(message: impl Into<String>) -> CliResult<T> {
    Err(CliError {
        message: message.into(),
        code: 1,
    })
}
/// The flags that set preset keys: an error about a value that a flag gave names the flag.
pub const FLAGS: &[(&str, &str)] = &[
    ("model.omega", "--omega"),
    ("sweep.from", "--from"),
    ("sweep.to", "--to"),
    ("sweep.steps", "--steps"),
    ("zero_one.samples", "--samples"),
    ("zero_one.n_cut", "--ncut"),
    ("zero_one.c_count", "--cs"),
    ("zero_one.seed", "--seed"),
    ("zero_one.c_range", "--c-range"),
];

/// A setting error for the command line; `set_by_flag` says which keys (`section.key`) flags
/// set. If a flag gave the value at fault the message names the flag ([`FLAGS`]), else the key
/// as `--set` takes it. It is a usage error (exit 2) when any of the flags was given (the rule
/// may relate two settings, e.g. samples and n_cut), else the preset's (exit 1).
pub fn setting_error(e: &SettingError, set_by_flag: &[(&str, bool)]) -> CliError {
    let name = e.name();
    let flag = set_by_flag
        .iter()
        .any(|&(key, given)| given && key == name)
        .then(|| FLAGS.iter().find(|(key, _)| *key == name))
        .flatten();
    let any_flag = set_by_flag.iter().any(|&(_, given)| given);
    // A rule or the value shown may name another setting ("be below sweep.to", "exceed 2·n_cut
    // (got samples = 100, n_cut = 4000)"), in full or by its bare key: by its flag too, if one
    // set it.
    let mut e = e.clone();
    for (key, flag) in FLAGS {
        if set_by_flag.iter().any(|&(k, given)| given && k == *key) {
            let bare = key.split_once('.').map_or(*key, |(_, k)| k);
            for text in [&mut e.rule, &mut e.value] {
                *text = replace_word(&replace_word(text, key, flag), bare, flag);
            }
        }
    }
    CliError {
        message: match flag {
            Some((_, flag)) => e.message_for(flag),
            None => e.to_string(),
        },
        code: if any_flag { 2 } else { 1 },
    }
}

/// `text` with every whole-word `word` (not inside a longer name of letters, digits, `_`, `.`
/// or `-`) replaced by `by`.
pub fn replace_word(text: &str, word: &str, by: &str) -> String {
    let part_of_name = |c: char| c.is_alphanumeric() || matches!(c, '_' | '.' | '-');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(word) {
        let before = rest[..i].chars().next_back();
        let after = rest[i + word.len()..].chars().next();
        let whole =
            before.is_none_or(|c| !part_of_name(c)) && after.is_none_or(|c| !part_of_name(c));
        out.push_str(&rest[..i]);
        out.push_str(if whole { by } else { word });
        rest = &rest[i + word.len()..];
    }
    out.push_str(rest);
    out
}

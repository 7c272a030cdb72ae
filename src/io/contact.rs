//! The contact statistics, rub regime and whirl of a motion in the files: the keys every JSON
//! document that describes a motion carries (`orbit --format json`, each step of `sweep --format
//! json`), and the columns of the sweep's CSV.

use std::fmt::Write as _;

use crate::analysis::contact::ContactStats;

/// The contact columns of `rubscope sweep --format csv`, after its others: the fraction of the
/// time in contact, entries into contact per forcing period, the deepest penetration r − 1, the
/// rub regime and the whirl direction (see [`crate::analysis::rub`]).
pub const CONTACT_CSV_COLUMNS: &str =
    "contact_fraction,impacts_per_period,max_penetration,regime,whirl";

/// The values of [`CONTACT_CSV_COLUMNS`] for `stats`, comma-separated.
pub fn contact_csv_values(stats: &ContactStats) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "{},{},{},{},{}",
        stats.contact_fraction,
        stats.impacts_per_period,
        stats.max_penetration,
        stats.regime.name(),
        stats.whirl.name()
    );
    s
}

/// Add the keys of `stats` to the JSON object `doc`: `periods` (as `contact_periods`, the window
/// measured), `contact_fraction`, `impacts`, `impacts_per_period`, `impacts_per_whirl` (null
/// unless the centre goes round), `max_penetration`, `peak_force`, `mean_force`,
/// `friction_energy` (per forcing period), `whirl_revolutions_per_period`, `forward_share`,
/// `forward_1x`, `backward_1x`, `directivity_1x`, `regime` and `whirl`.
pub fn add_contact_keys(doc: &mut serde_json::Value, stats: &ContactStats) {
    let (Some(map), Ok(serde_json::Value::Object(keys))) =
        (doc.as_object_mut(), serde_json::to_value(stats))
    else {
        return;
    };
    for (key, value) in keys {
        let key = if key == "periods" {
            "contact_periods".to_string()
        } else {
            key
        };
        map.insert(key, value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::rub::{RubRegime, Whirl};

    #[test]
    fn the_keys_and_columns_name_the_regime_and_whirl() {
        let stats = ContactStats {
            contact_fraction: 0.25,
            impacts_per_period: 1.0,
            max_penetration: 0.04,
            regime: RubRegime::PartialRub,
            whirl: Whirl::Backward,
            periods: 2.0,
            ..Default::default()
        };
        assert_eq!(
            contact_csv_values(&stats),
            "0.25,1,0.04,partial-rub,backward"
        );
        assert_eq!(CONTACT_CSV_COLUMNS.split(',').count(), 5);
        let sweep = crate::io::sweep::SWEEP_CSV_HEADER;
        assert!(
            sweep
                .trim_end()
                .ends_with(&format!(",{CONTACT_CSV_COLUMNS}"))
        );
        let mut doc = serde_json::json!({"omega": 3.6});
        add_contact_keys(&mut doc, &stats);
        assert_eq!(doc["regime"], "partial-rub");
        assert_eq!(doc["whirl"], "backward");
        assert_eq!(doc["contact_periods"], 2.0);
        assert_eq!(doc["omega"], 3.6);
        assert!(doc["impacts_per_whirl"].is_null());
        for key in [
            "contact_fraction",
            "impacts_per_period",
            "max_penetration",
            "peak_force",
        ] {
            assert!(doc[key].is_number(), "{key}");
        }
        assert!(doc["friction_energy"].is_number());
    }
}

//! Data the tests of every face share, computed once per test process (not used by the program
//! itself).

use crate::orbit::Family;

/// The paper's family over ω ∈ [4.5, 4.6], computed once: the period-1 orbit, stable up to its
/// first period doubling at ω ≈ 4.556, unstable beyond, and the period-2 branch switched onto
/// there.
pub fn first_doubling_family() -> &'static Family {
    static FAMILY: std::sync::OnceLock<Family> = std::sync::OnceLock::new();
    FAMILY.get_or_init(|| {
        crate::session::orbits::orbit_family(
            &crate::preset::Preset::default().model,
            4.5,
            4.6,
            &crate::model::Rotor::initial_state(),
            &crate::simulate::CancelToken::new(),
            &mut |_| {},
        )
        .unwrap_or_default()
    })
}

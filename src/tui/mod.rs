//! The explorer: state and update ([`app`]), the key table ([`keys`]), the panels ([`view`]) and
//! the event loop ([`event`]).

pub mod app;
pub mod keys;

//! The figures of the `thermoreg` command line, as a library so that the tests lay out and
//! render the very figures the binary writes (cli/tests/figures.rs): their data and labels
//! ([`figures`]), their layout in pixels ([`layout`]) and the painting ([`plot`]).

pub mod figures;
pub mod layout;
pub mod plot;

//! `strata integrate`

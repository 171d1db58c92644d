//! Integration tests.

mod monte_carlo;

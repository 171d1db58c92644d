/// Defines one test per backend: `backend_test!(name, |backend| { ... })` makes
/// `name_embree` and `name_bvh` (after ripgrep's `rgtest!`).
macro_rules! backend_test {
    ($name:ident, |$backend:ident| $body:block) => {
        mod $name {
            #[allow(unused_imports)]
            use super::*;

            fn run($backend: strata::accel::Backend) $body

            #[test]
            fn embree() {
                run(strata::accel::Backend::Embree)
            }

            #[test]
            fn bvh() {
                run(strata::accel::Backend::Bvh)
            }
        }
    };
}

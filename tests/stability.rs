//! Every stiff or extreme case of the stability suite, one test each: it renders finite and as
//! its handling says (held to the f64 reference and its own exact check), or is refused with a
//! clear error. The cases are the suite's own table, which `phong report --stability` prints.

use libtest_mimic::{Arguments, Failed, Trial};
use phong::render::Gpu;
use phong::report::stability;

fn main() {
    let cases = stability::cases();
    assert!(cases.len() >= 25, "the suite holds {} cases", cases.len());
    let trials = cases
        .into_iter()
        .map(|case| {
            Trial::test(case.name, move || {
                // A device of its own: trials run on threads side by side, and a device's
                // uncaught errors would mix theirs.
                let gpu = Gpu::headless().map_err(|e| Failed::from(e.to_string()))?;
                let result = stability::run(&case, &gpu);
                if result.passed {
                    Ok(())
                } else {
                    Err(Failed::from(result.outcome))
                }
            })
        })
        .collect();
    libtest_mimic::run(&Arguments::from_args(), trials).exit();
}

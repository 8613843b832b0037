//! Model text to an evaluated kernel: every model the front end accepts — mutated
//! repository models, or random valid models built from the input's bytes — must yield
//! a kernel whose emitted text, interpreted, equals its symbolic equations, a listing
//! that reads back to them, and equations that satisfy Lagrange's equations.
#![no_main]

use tests::random_model::{Choices, random_model};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let seed = rest.iter().fold(0u64, |h, &b| h.rotate_left(5) ^ u64::from(b));
    let text = if mode % 2 == 0 {
        String::from_utf8_lossy(rest).into_owned()
    } else {
        let choices: Vec<u32> = rest.chunks(4).map(|c| c.iter().fold(0u32, |v, &b| (v << 8) | u32::from(b))).collect();
        random_model(&mut Choices::new(&choices))
    };
    match model_spec::compile("fuzz.eom", &text) {
        Ok(c) => {
            if let Err(e) = tests::differential::check(&c, seed) {
                panic!("{e}\n--- model ---\n{text}");
            }
        }
        // A random model the generator built must compile; arbitrary text need not.
        Err(r) => assert!(mode % 2 == 0, "a generated model was rejected:\n{text}\n{r}"),
    }
});

//! Any text: the front end answers with a model or located diagnostics, never a panic,
//! and a model it accepts always generates.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match model_spec::compile("fuzz.eom", &text) {
        Ok(c) => {
            let _ = c.warnings.render_plain();
            let g = codegen::generate(&c, "fuzz.eom");
            assert!(g.kernel.starts_with("// @generated"));
        }
        Err(r) => {
            assert!(r.has_errors(), "an Err report without an error");
            for d in &r.diagnostics {
                assert!(!d.message.starts_with("internal error"), "the parser panicked: {text:?}");
                assert!(d.span.lo <= d.span.hi && d.span.hi <= text.len(), "span outside the text");
                assert!(text.is_char_boundary(d.span.lo) && text.is_char_boundary(d.span.hi), "span splits a character");
            }
            let _ = r.render_plain();
        }
    }
});

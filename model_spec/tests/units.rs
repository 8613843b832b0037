//! Units as text (as kernels carry them) read back as dimensions by the model grammar's
//! own unit parser: every declared unit of every bundled model gives the dimension the
//! front end computed for it, and malformed units are errors naming the problem.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use model_spec::{Dim, unit_dim};

#[test]
fn written_units_read_back_as_their_dimensions() {
    assert_eq!(unit_dim("N*m/rad"), Ok(Dim::JOULE));
    assert_eq!(unit_dim("J"), Ok(Dim::JOULE));
    assert_eq!(unit_dim("m/s"), Ok(Dim::new(0, 1, -1)));
    assert_eq!(unit_dim("N*s/m"), Ok(Dim::new(1, 0, -1)));
    assert_eq!(unit_dim("kg*m^2"), Ok(Dim::new(1, 2, 0)));
    assert_eq!(unit_dim("1/s^2"), Ok(Dim::new(0, 0, -2)));
    assert_eq!(unit_dim("(kg*m)/(s^2)"), Ok(Dim::new(1, 1, -2)));
    assert_eq!(unit_dim("1"), Ok(Dim::ONE));
    assert_eq!(unit_dim("rad"), Ok(Dim::ONE));
}

#[test]
fn malformed_units_are_named_errors() {
    let e = unit_dim("N/mm").unwrap_err();
    assert!(e.contains("unknown unit `mm`"), "{e}");
    assert!(unit_dim("N m").unwrap_err().contains("unexpected token"));
    assert!(unit_dim("").is_err());
    assert!(unit_dim("2*m").unwrap_err().contains("number other than 1"));
}

#[test]
fn every_bundled_model_unit_reads_back() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let c = model_spec::compile_path(&path).unwrap_or_else(|r| panic!("{r}"));
        let m = &c.model;
        for s in m.params.iter().chain(&m.coords).chain(&m.inputs) {
            assert_eq!(unit_dim(&s.unit), Ok(s.dim), "{}: `{}` in {}", path.display(), s.unit, s.name);
        }
    }
}

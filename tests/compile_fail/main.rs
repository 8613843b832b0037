// A crate that embeds a malformed model: it must not compile, and the error must
// name the model file, line and column.
mod kernel {
    eom_macros::include_model!("models/bad_unit.eom");
}

fn main() {}

//! A command's context: the model and its parameter set, validated once here — every
//! command and analysis downstream takes the [`ValidSet`] and never validates again —
//! with the names a report needs and what the tool knows of its model.

use crate::error::{Fail, Res};
use crate::preset::{ModeNamer, Opened};
use analysis::{Parametric, ValidSet};

/// The model, its validated set, and the tool's knowledge of it.
pub struct Session<'m> {
    /// The parameter set, validated.
    pub set: ValidSet<'m>,
    /// The set's name (`loaded_100t`, a path).
    pub name: String,
    /// `MODEL with SET`, the start of every report's title.
    pub title: String,
    /// A model a track drives while `set`'s model is scanned, with its validated set.
    pub companion: Option<ValidSet<'m>>,
    /// The tool's names for modes.
    pub mode_name: ModeNamer,
    /// Track charts by unit: (unit, file suffix, what).
    pub track_charts: &'static [(&'static str, &'static str, &'static str)],
    /// The set's amplitude-dependent parameters (their values in `set` are at rest).
    pub laws: Vec<analysis::amplitude::AmplitudeLaw>,
}

impl std::fmt::Debug for Session<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session").field("set", &self.set).field("name", &self.name).finish()
    }
}

impl<'m> Session<'m> {
    /// Validates the opened set (the one validation on the way to any analysis): an invalid
    /// set is `ORIGIN: the model's reason [invalid]`.
    pub fn new(
        opened: &'m Opened,
        mode_name: ModeNamer,
        track_charts: &'static [(&'static str, &'static str, &'static str)],
    ) -> Res<Session<'m>> {
        let model = opened.model.parametric();
        let values =
            opened.values.clone().ok_or_else(|| Fail(format!("model `{}` needs a parameter set: give --params FILE", model.name())))?;
        let invalid = |origin: &str, e: analysis::AnalysisError| Fail(format!("{origin}: {e} [invalid]"));
        let set = ValidSet::new(model, values).map_err(|e| invalid(&opened.origin, e))?;
        let companion = match &opened.companion {
            Some((m, v)) => Some(ValidSet::new(m.as_ref(), v.clone()).map_err(|e| invalid(&opened.origin, e))?),
            None => None,
        };
        let title = format!("{} with {}", model.name(), opened.name);
        Ok(Session { set, name: opened.name.clone(), title, companion, mode_name, track_charts, laws: opened.laws.clone() })
    }

    /// The model.
    pub fn model(&self) -> &'m dyn Parametric {
        self.set.model()
    }

    /// The title of a linear analysis (modes, static deflection, stability, study,
    /// optimize), which omits the model's friction elements: it says so when there are any.
    pub fn linear_title(&self) -> String {
        match self.set.friction().len() {
            0 => self.title.clone(),
            n => format!("{} (linear: its {n} friction element(s) omitted)", self.title),
        }
    }

    /// The model a track drives: the companion if there is one, else the model itself.
    pub fn track(&self) -> &ValidSet<'m> {
        self.companion.as_ref().unwrap_or(&self.set)
    }
}

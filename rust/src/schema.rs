//! The outputs of the models as the public API names them: one row an output with its
//! unit, its meaning and its shape (one value a solve, one a road wheel, one a span). The
//! Python layer builds its result attributes' documentation, its sweeps' columns and
//! their labelled (xarray) attributes from these tables, and the docs' output table is
//! generated from them; angles are in degrees and named `_deg`.

/// The shape of an output of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Per {
    /// One value.
    Point,
    /// One value a road wheel, sprocket end first.
    Wheel,
    /// One value a span between adjacent road wheels, sprocket end first.
    Span,
}

impl Per {
    /// The shape's public name (the name of a sweep's extra dimension, "" for none).
    pub fn name(self) -> &'static str {
        match self {
            Per::Point => "",
            Per::Wheel => "wheel",
            Per::Span => "span",
        }
    }
}

/// One output: its public name, unit (as written in the docs: `kN/m^2`), meaning and shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    pub per: Per,
}

/// A scalar output's row.
pub const fn point(name: &'static str, unit: &'static str, meaning: &'static str) -> OutputSpec {
    OutputSpec {
        name,
        unit,
        meaning,
        per: Per::Point,
    }
}

/// The table of a model by its public name ("periodic" or "general").
pub fn outputs_of(model: &str) -> Option<Vec<OutputSpec>> {
    match model {
        "periodic" => Some(crate::outputs::PERIODIC_OUTPUTS.to_vec()),
        "general" => Some(
            crate::general::outputs::GENERAL_COLUMNS
                .iter()
                .map(|(spec, _)| *spec)
                .collect(),
        ),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every name once in a table, every row documented, angles in degrees by name.
    #[test]
    fn tables_are_well_formed() {
        for model in ["periodic", "general"] {
            let rows = outputs_of(model).unwrap();
            for (i, r) in rows.iter().enumerate() {
                assert!(
                    !r.unit.is_empty() && !r.meaning.is_empty(),
                    "{model} {}",
                    r.name
                );
                assert!(
                    rows[..i].iter().all(|q| q.name != r.name),
                    "{model}: {} twice",
                    r.name
                );
                assert_eq!(r.unit == "deg", r.name.ends_with("_deg"), "{}", r.name);
            }
        }
        assert!(outputs_of("other").is_none());
    }
}

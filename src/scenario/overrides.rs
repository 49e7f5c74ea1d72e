//! Overrides of a scenario's cable, integrator and simulation values by name: what
//! `towed-tma simulate`'s flags replace, and what the Python bindings' keyword arguments
//! replace, in one place.

use super::{DragLaw, MethodName, Scenario};

/// Values that replace a scenario's; `None` keeps the scenario's. [`Overrides::apply`]
/// writes them in; validate the scenario afterwards ([`Scenario::validate`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// Links in every cable (non-array) section.
    pub cable_links: Option<usize>,
    /// Links in the array section(s).
    pub array_links: Option<usize>,
    /// The drag law.
    pub drag: Option<DragLaw>,
    /// The normal added-mass coefficient `ca` of every section (dimensionless).
    pub added_mass: Option<f64>,
    /// The integration method.
    pub method: Option<MethodName>,
    /// The cable model's dimensions (`[cable] dimensions`: 3 or 2).
    pub dimensions: Option<u8>,
    /// The adaptive methods' relative and absolute tolerance (both).
    pub tol: Option<f64>,
    /// The fixed RK4 step, s.
    pub dt_s: Option<f64>,
    /// The output interval `simulation.every_s`, s.
    pub every_s: Option<f64>,
    /// The duration `simulation.duration_s`, s.
    pub duration_s: Option<f64>,
}

impl Overrides {
    /// Writes the set values into `sc` (not validated).
    pub fn apply(&self, sc: &mut Scenario) {
        for s in &mut sc.cable.sections {
            if s.array {
                if let Some(m) = self.array_links {
                    s.links = m;
                }
            } else if let Some(n) = self.cable_links {
                s.links = n;
            }
            if let Some(ca) = self.added_mass {
                s.ca = ca;
            }
        }
        if let Some(d) = self.drag {
            sc.cable.drag = d;
        }
        if let Some(m) = self.method {
            sc.integrator.method = Some(m);
        }
        if let Some(d) = self.dimensions {
            sc.cable.dimensions = d;
        }
        if let Some(dt) = self.dt_s {
            sc.integrator.dt_s = dt;
        }
        if let Some(tol) = self.tol {
            sc.integrator.rel_tol = Some(tol);
            sc.integrator.abs_tol = Some(tol);
        }
        if let Some(e) = self.every_s {
            sc.simulation.every_s = e;
        }
        if let Some(d) = self.duration_s {
            sc.simulation.duration_s = d;
        }
    }
}

impl DragLaw {
    /// The law called `name` (as in scenario files: `morison`, `paper`).
    pub fn from_name(name: &str) -> Option<DragLaw> {
        [DragLaw::Morison, DragLaw::Paper]
            .into_iter()
            .find(|d| d.name() == name)
    }
}

impl MethodName {
    /// The method called `name` (as in scenario files: `adaptive`, `dopri5`, `implicit`,
    /// `rk4`).
    pub fn from_name(name: &str) -> Option<MethodName> {
        [
            MethodName::Adaptive,
            MethodName::Dopri5,
            MethodName::Implicit,
            MethodName::Rk4,
        ]
        .into_iter()
        .find(|m| m.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for d in [DragLaw::Morison, DragLaw::Paper] {
            assert_eq!(DragLaw::from_name(d.name()), Some(d));
        }
        for m in [
            MethodName::Adaptive,
            MethodName::Dopri5,
            MethodName::Implicit,
            MethodName::Rk4,
        ] {
            assert_eq!(MethodName::from_name(m.name()), Some(m));
        }
        assert_eq!(DragLaw::from_name("stokes"), None);
    }

    #[test]
    fn apply_replaces_only_what_is_set() {
        let base = Scenario::paper();
        let mut sc = base.clone();
        Overrides::default().apply(&mut sc);
        assert_eq!(sc, base);
        let o = Overrides {
            cable_links: Some(3),
            array_links: Some(2),
            drag: Some(DragLaw::Paper),
            added_mass: Some(0.0),
            ..Overrides::default()
        };
        o.apply(&mut sc);
        for s in &sc.cable.sections {
            assert_eq!(s.links, if s.array { 2 } else { 3 });
            assert_eq!(s.ca, 0.0);
        }
        assert_eq!(sc.cable.drag, DragLaw::Paper);
        assert_eq!(sc.integrator, base.integrator);
        sc.validate().unwrap();
    }
}

//! The operations a study class offers, by the names AnyBody gives them, in the order a user
//! runs them: what an editor shows on a study and what a run may ask for. The mechanics maps
//! the names to what it runs.

use super::Catalog;

/// The operations of a design study that varies its parameters over a grid.
const PARAMETER_STUDY: &[&str] = &["ParameterStudy"];
/// The operations of an optimisation study.
const OPTIMIZATION_STUDY: &[&str] = &["Optimization"];
/// The operations of a kinematic parameter identification.
const PARAMETER_OPTIMIZATION_STUDY: &[&str] = &["ParameterOptimization"];
/// The operations of a study that has a mechanical system and can balance its forces.
const DYNAMICS_STUDY: &[&str] = &["InitialConditions", "Kinematics", "InverseDynamics"];
/// The operations of any other study: its motion only.
const KINEMATICS_STUDY: &[&str] = &["InitialConditions", "Kinematics"];

impl Catalog {
    /// The operations a study of `class` offers (AnyBody's current names), in the order a user
    /// runs them.
    pub fn study_operations(&self, class: &str) -> &'static [&'static str] {
        if self.is_subclass_of(class, "AnyParamStudy") {
            PARAMETER_STUDY
        } else if self.is_subclass_of(class, "AnyOptStudy") {
            OPTIMIZATION_STUDY
        } else if self.is_subclass_of(class, "AnyOptKinStudy") {
            PARAMETER_OPTIMIZATION_STUDY
        } else if self.is_subclass_of(class, "AnyMechStudy")
            || self.is_subclass_of(class, "AnyBodyStudy")
        {
            DYNAMICS_STUDY
        } else {
            KINEMATICS_STUDY
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::catalog::catalog;

    #[test]
    fn each_study_class_offers_its_operations() {
        let catalog = catalog();
        assert_eq!(
            catalog.study_operations("AnyBodyStudy"),
            ["InitialConditions", "Kinematics", "InverseDynamics"]
        );
        assert_eq!(
            catalog.study_operations("AnyKinStudy"),
            ["InitialConditions", "Kinematics"]
        );
        assert_eq!(
            catalog.study_operations("AnyParamStudy"),
            ["ParameterStudy"]
        );
        assert_eq!(catalog.study_operations("AnyOptStudy"), ["Optimization"]);
        assert_eq!(
            catalog.study_operations("AnyOptKinStudy"),
            ["ParameterOptimization"]
        );
    }
}

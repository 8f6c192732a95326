//! # drake-fmi: the FMI C types
//!
//! The one copy of the standard's C declarations, shared by the export layer
//! (`drake-fmu-export`, which defines the functions) and the importer (`drake-fmu`, which
//! calls them): [`fmi2`] for FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), and the
//! [`Interface`] an instance is created for. No dependencies and no code beyond
//! declarations, so an FMU binary pays nothing for it. FMI 3.0 goes beside [`fmi2`] as its
//! own module.

#![forbid(unsafe_code)]

pub mod fmi2;

/// The FMI interface of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    /// Model Exchange: the master integrates.
    ModelExchange,
    /// Co-Simulation: the FMU steps itself.
    CoSimulation,
}

impl Interface {
    /// The name as in the standard ("ModelExchange", "CoSimulation").
    pub fn as_str(self) -> &'static str {
        match self {
            Interface::ModelExchange => "ModelExchange",
            Interface::CoSimulation => "CoSimulation",
        }
    }
}

impl std::fmt::Display for Interface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::Interface;

    #[test]
    fn interface_names_are_the_standards() {
        assert_eq!(Interface::ModelExchange.to_string(), "ModelExchange");
        assert_eq!(Interface::CoSimulation.as_str(), "CoSimulation");
    }
}

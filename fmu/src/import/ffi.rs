//! The C side of an imported FMU: the standard's types and function types (re-exported from
//! [`drake_fmi::fmi2`]), the tables of resolved functions, and the logger shim
//! (`csrc/logger_shim.c`).
//!
//! Statuses are read as plain `c_int` ([`Status`], not the Rust enum) so that an out-of-range
//! value from a foreign binary is not undefined behaviour.

use std::os::raw::{c_char, c_int, c_void};

pub use drake_fmi::fmi2::*;

/// The functions every FMU exports (both interfaces).
#[derive(Clone, Copy)]
pub struct CommonFunctions {
    pub get_types_platform: GetString,
    pub get_version: GetString,
    pub set_debug_logging: SetDebugLogging,
    pub instantiate: Instantiate,
    pub free_instance: FreeInstance,
    pub setup_experiment: SetupExperiment,
    pub enter_initialization_mode: Unary,
    pub exit_initialization_mode: Unary,
    pub terminate: Unary,
    pub reset: Unary,
    pub get_real: GetReal,
    pub get_integer: GetInteger,
    pub get_boolean: GetInteger,
    pub get_string: GetStringValues,
    pub set_real: SetReal,
    pub set_integer: SetInteger,
    pub set_boolean: SetInteger,
    pub set_string: SetStringValues,
    pub get_fmu_state: GetState,
    pub set_fmu_state: SetState,
    pub free_fmu_state: GetState,
    pub serialized_fmu_state_size: SerializedSize,
    pub serialize_fmu_state: Serialize,
    pub deserialize_fmu_state: Deserialize,
    pub get_directional_derivative: DirectionalDerivative,
}

/// The Model Exchange functions.
#[derive(Clone, Copy)]
pub struct ModelExchangeFunctions {
    pub enter_event_mode: Unary,
    pub new_discrete_states: NewDiscreteStates,
    pub enter_continuous_time_mode: Unary,
    pub completed_integrator_step: CompletedIntegratorStep,
    pub set_time: SetTime,
    pub set_continuous_states: SetStates,
    pub get_derivatives: GetVector,
    pub get_event_indicators: GetVector,
    pub get_continuous_states: GetVector,
    pub get_nominals_of_continuous_states: GetVector,
}

/// The Co-Simulation functions.
#[derive(Clone, Copy)]
pub struct CoSimulationFunctions {
    pub set_real_input_derivatives: SetRealInputDerivatives,
    pub get_real_output_derivatives: GetRealOutputDerivatives,
    pub do_step: DoStep,
    pub cancel_step: Unary,
    pub get_status: GetStatus,
    pub get_real_status: GetRealStatus,
    pub get_integer_status: GetStatus,
    pub get_boolean_status: GetBooleanStatus,
    pub get_string_status: GetStringStatus,
}

/// The sink the C shim calls with each formatted message.
pub type LogSink = unsafe extern "C" fn(
    context: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// The environment handed to an FMU as `componentEnvironment`; layout shared with
/// `drake_fmu_log_environment` in `csrc/logger_shim.c`.
#[repr(C)]
pub struct LogEnvironment {
    /// Called with every message.
    pub sink: LogSink,
    /// Passed back to `sink`.
    pub context: *mut c_void,
}

extern "C" {
    /// The variadic `fmi2CallbackLogger` of `csrc/logger_shim.c`: formats with `vsnprintf`
    /// and calls the [`LogEnvironment`]'s sink.
    pub fn drake_fmu_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: c_int,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

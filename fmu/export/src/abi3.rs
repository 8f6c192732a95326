//! The 75 functions of the FMI 3.0 C API, written once over the same
//! [`Instance`](crate::instance::Instance) as FMI 2.0, generic in the exported model;
//! [`export_fmu!`](crate::export_fmu) monomorphises them under their C names next to the
//! fmi2 ones.
//!
//! This layer only translates: C arguments (checked: NULL is `fmi3Error` except where the
//! standard makes it a no-op; array lengths against `nValues`), FMI 3.0 value references
//! (one space across types, checked against the function's type, see
//! [`Layout3`]), statuses, and the intermediate-update callback,
//! which is called with no reference to the instance alive (the step is resumed after it).
//! The call-sequence table is [`fsm3`](crate::fsm3); everything else is the instance layer's.
//!
//! Variable types: Float64, Int32, UInt64, Boolean and Clock exist in this FMU; the getters
//! and setters of the other types accept only `nValueReferences = 0`.

use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};

use drake_fmi::fmi3::*;

use super::description::LOG_CATEGORIES;
use super::fsm::Phase;
use super::fsm3::Call3;
use super::glue::{self, array, array_mut, opt_str, out, panic_message, NewInstance, Resources};
use super::instance::{
    CoSimulationFlags, EventUpdate, Failure, Interface, IntermediateUpdate, Logger, Outcome,
    Status, StepOutcome, StepProgress,
};
use super::layout::Layout;
use super::layout3::{Form3, Layout3, Type3};
use super::Exported;

type Inst<E> = glue::Inst<E>;

/// Runs `f` on the instance behind `c` (see [`glue::with`]).
///
/// # Safety
/// `c` is NULL or an instance of `E` not yet freed.
unsafe fn with<E: Exported>(
    c: fmi3Instance,
    call: Call3,
    f: impl FnOnce(&mut Inst<E>) -> Outcome,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { glue::with::<E, Call3>(c, call, f) }.into()
}

/// `n_values` must be the number of values the value references `vrs` hold (resolved as
/// type `ty`; `None`: any type, the partial derivatives): one per scalar, one per element of
/// an array. The error names `what` (`nValues`, `nSeed`, `nSensitivity`) and the arrays.
fn check_n_values<E: Exported>(
    inst: &Inst<E>,
    vrs: &[fmi3ValueReference],
    ty: Option<Type3>,
    n_values: usize,
    what: &str,
) -> Outcome<()> {
    let n = inst.count_values(vrs, |i, r| i.slot3(ty, r))?;
    if n == n_values {
        return Ok(());
    }
    let l3 = inst.layout3.as_ref().expect("an FMI 3.0 instance");
    let arrays: Vec<String> = vrs
        .iter()
        .filter_map(|&r| l3.get(r).filter(|v| v.len > 1))
        .map(|v| format!("'{}' has {}", v.name, v.len))
        .collect();
    let why = if arrays.is_empty() {
        "one per scalar variable".to_string()
    } else {
        format!(
            "one per scalar, one per element of an array: {}",
            arrays.join(", ")
        )
    };
    Err(Failure::usage(format!(
        "{what} = {n_values}, but the {} value references hold {n} values ({why})",
        vrs.len()
    )))
}
/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    VERSION.as_ptr() as *const c_char
}

/// The FMI 3.0 view of `layout` that the importer's `token` names: the description in one
/// of the [`Form3`]s (with or without clocks, scalars or arrays).
fn identify<S: drake_core::System>(
    layout: &Layout,
    sys: &S,
    token: Option<&str>,
) -> Result<Option<Layout3>, String> {
    let Some(token) = token else {
        return Err("instantiationToken is NULL".into());
    };
    for form in Form3::ALL {
        let l3 = Layout3::new(layout, sys, form);
        if l3.token == token {
            return Ok(Some(l3));
        }
    }
    Err(format!(
        "instantiationToken {token} does not match this FMU's token {} (is the modelDescription.xml from another build?)",
        Layout3::new(layout, sys, Form3::default()).token
    ))
}

/// `fmi3InstantiateModelExchange`.
///
/// # Safety
/// Pointer arguments are NULL or valid as the FMI standard requires.
pub unsafe fn instantiate_model_exchange<E: Exported>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: NULL or NUL-terminated strings.
    let (name, token, resources) = unsafe {
        (
            opt_str(instance_name),
            opt_str(token),
            opt_str(resource_path),
        )
    };
    glue::instantiate::<E>(
        NewInstance {
            call: "fmi3InstantiateModelExchange",
            name,
            resources: resources.map(Resources::Path),
            interface: Interface::ModelExchange,
        },
        |n| Logger::new3(log_message, env, n, logging_on != 0),
        |layout, sys| identify(layout, sys, token),
        |_| {},
    )
}

/// `fmi3InstantiateCoSimulation`: `eventModeUsed`, `earlyReturnAllowed` and the
/// intermediate-update callback select how steps return (see
/// [`co_simulation`](crate::instance)); no variable has `intermediateUpdate = true`, so
/// `nRequiredIntermediateVariables` must be 0.
///
/// # Safety
/// Pointer arguments are NULL or valid as the FMI standard requires.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<E: Exported>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    _required: *const fmi3ValueReference,
    n_required: usize,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // SAFETY: NULL or NUL-terminated strings.
    let (name, token, resources) = unsafe {
        (
            opt_str(instance_name),
            opt_str(token),
            opt_str(resource_path),
        )
    };
    glue::instantiate::<E>(
        NewInstance {
            call: "fmi3InstantiateCoSimulation",
            name,
            resources: resources.map(Resources::Path),
            interface: Interface::CoSimulation,
        },
        |n| Logger::new3(log_message, env, n, logging_on != 0),
        |layout, sys| {
            if n_required > 0 {
                return Err(format!(
                    "nRequiredIntermediateVariables = {n_required}, but no variable of this FMU has intermediateUpdate = true"
                ));
            }
            identify(layout, sys, token)
        },
        |inst| {
            inst.cs = CoSimulationFlags {
                event_mode: event_mode_used != 0,
                early_return: early_return_allowed != 0,
                intermediate_update: intermediate_update.is_some(),
            };
            inst.intermediate_update =
                intermediate_update.map(|callback| IntermediateUpdate { callback, env });
        },
    )
}

/// `fmi3InstantiateScheduledExecution`: not supported (NULL, with a message).
///
/// # Safety
/// Pointer arguments are NULL or valid as the FMI standard requires.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<E: Exported>(
    instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3PreemptionCallback,
    _unlock: fmi3PreemptionCallback,
) -> fmi3Instance {
    // SAFETY: NULL or a NUL-terminated string.
    let name = unsafe { opt_str(instance_name) }.unwrap_or("");
    Logger::new3(log_message, env, name, true).log(
        Status::Error,
        "logStatusError",
        "fmi3InstantiateScheduledExecution: this FMU does not support Scheduled Execution (its model description has no ScheduledExecution element)",
    );
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`: NULL is a no-op.
///
/// # Safety
/// `c` is NULL or an instance of this model not yet freed.
pub unsafe fn free_instance<E: Exported>(c: fmi3Instance) {
    // SAFETY: forwarded contract.
    unsafe { glue::free_instance::<E>(c) }
}

/// `fmi3SetDebugLogging`: turns the given categories (all when `nCategories = 0`) on or off.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn set_debug_logging<E: Exported>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::SetDebugLogging, |inst| {
            let cats = array(categories, n, "categories")?;
            let mut indices = Vec::with_capacity(cats.len());
            for &p in cats {
                match opt_str(p) {
                    Some(name) => match crate::instance::log::category_index(name) {
                        Some(i) => indices.push(i),
                        None => {
                            return Err(Failure::usage(format!(
                                "unknown log category '{name}' (known: {})",
                                LOG_CATEGORIES
                                    .iter()
                                    .map(|(c, _)| *c)
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )))
                        }
                    },
                    None => return Err(Failure::usage("a category is NULL")),
                }
            }
            inst.log.set_categories(logging_on != 0, &indices);
            Ok(Status::Ok)
        })
    }
}

/// `fmi3EnterInitializationMode`: the experiment, then Initialization Mode.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn enter_initialization_mode<E: Exported>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::EnterInitializationMode, |inst| {
            inst.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start_time,
                (stop_time_defined != 0).then_some(stop_time),
            )?;
            inst.enter_initialization_mode()
        })
    }
}

macro_rules! unary {
    ($(#[$doc:meta])* $fn_name:ident, $call:ident, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $fn_name<E: Exported>(c: fmi3Instance) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { with::<E>(c, Call3::$call, |inst| inst.$method()) }
        }
    };
}

unary!(
    /// `fmi3ExitInitializationMode`.
    exit_initialization_mode, ExitInitializationMode, exit_initialization_mode
);
unary!(
    /// `fmi3EnterEventMode`.
    enter_event_mode, EnterEventMode, enter_event_mode_checked
);
unary!(
    /// `fmi3Terminate`.
    terminate, Terminate, terminate
);
unary!(
    /// `fmi3Reset`.
    reset, Reset, reset
);
unary!(
    /// `fmi3EnterContinuousTimeMode`.
    enter_continuous_time_mode, EnterContinuousTimeMode, enter_continuous_time_mode
);
unary!(
    /// `fmi3EnterStepMode`.
    enter_step_mode, EnterStepMode, enter_step_mode
);

macro_rules! never {
    ($(#[$doc:meta])* $fn_name:ident, $call:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $fn_name<E: Exported>(c: fmi3Instance) -> fmi3Status {
            // SAFETY: forwarded; the table refuses the call in every state.
            unsafe { with::<E>(c, $call, |_| Ok(Status::Ok)) }
        }
    };
}

never!(
    /// `fmi3EnterConfigurationMode` (no structural parameters: always an error).
    enter_configuration_mode, Call3::EnterConfigurationMode
);
never!(
    /// `fmi3ExitConfigurationMode` (no structural parameters: always an error).
    exit_configuration_mode, Call3::ExitConfigurationMode
);
never!(
    /// `fmi3EvaluateDiscreteStates` (`providesEvaluateDiscreteStates = false`).
    evaluate_discrete_states, Call3::EvaluateDiscreteStates
);

// -------------------------------------------------------------------------------------------
// Values.

/// Gets `vrs` of type `ty` through `write(j, value)` after the argument checks.
///
/// # Safety
/// Standard pointer contract.
unsafe fn get_typed<E: Exported, T>(
    c: fmi3Instance,
    call: &'static str,
    ty: Type3,
    (vr, nvr, values, n_values): (*const fmi3ValueReference, usize, *mut T, usize),
    convert: impl Fn(f64) -> T,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::Get(call), |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            check_n_values::<E>(inst, vr, Some(ty), n_values, "nValues")?;
            let values = array_mut(values, n_values, "values")?;
            inst.get_with(
                vr,
                |i, r| i.slot3(Some(ty), r),
                |j, v| values[j] = convert(v),
            )
        })
    }
}

/// Sets `vrs` of type `ty` from `values` through `convert` (which may refuse a value).
///
/// # Safety
/// Standard pointer contract.
unsafe fn set_typed<E: Exported, T: Copy>(
    c: fmi3Instance,
    call: &'static str,
    ty: Type3,
    (vr, nvr, values, n_values): (*const fmi3ValueReference, usize, *const T, usize),
    convert: impl Fn(T) -> Outcome<f64>,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::Set(call), |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            check_n_values::<E>(inst, vr, Some(ty), n_values, "nValues")?;
            let values = array(values, n_values, "values")?;
            let converted = values
                .iter()
                .map(|&v| convert(v))
                .collect::<Outcome<Vec<f64>>>()?;
            inst.set_with(vr, |i, r| i.slot3(Some(ty), r), |j| converted[j])
        })
    }
}

/// The largest integer an f64 (the system's parameter type) holds exactly.
const EXACT: u64 = 1 << 53;

macro_rules! typed {
    ($(#[$doc:meta])* $get:ident, $set:ident, $cget:literal, $cset:literal, $t:ty, $ty:expr,
     |$g:ident| $to:expr, |$s:ident| $from:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $get<E: Exported>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *mut $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { get_typed::<E, $t>(c, $cget, $ty, (vr, nvr, values, n_values), |$g| $to) }
        }
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $set<E: Exported>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *const $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { set_typed::<E, $t>(c, $cset, $ty, (vr, nvr, values, n_values), |$s| $from) }
        }
    };
}

typed!(
    /// `fmi3GetFloat64`, `fmi3SetFloat64`.
    get_float64, set_float64, "fmi3GetFloat64", "fmi3SetFloat64", fmi3Float64, Type3::Float64,
    |v| v, |v| Ok(v)
);
typed!(
    /// `fmi3GetInt32`, `fmi3SetInt32`.
    get_int32, set_int32, "fmi3GetInt32", "fmi3SetInt32", fmi3Int32, Type3::Int32,
    |v| v.round() as i32, |v| Ok(f64::from(v))
);
typed!(
    /// `fmi3GetUInt64`, `fmi3SetUInt64` (values up to 2^53: the system holds them in an f64).
    get_uint64, set_uint64, "fmi3GetUInt64", "fmi3SetUInt64", fmi3UInt64, Type3::UInt64,
    |v| v.round() as u64,
    |v| if v <= EXACT {
        Ok(v as f64)
    } else {
        Err(Failure::usage(format!(
            "UInt64 value {v} is above 2^53, the largest this FMU holds exactly; the value is unchanged"
        )))
    }
);
typed!(
    /// `fmi3GetBoolean`, `fmi3SetBoolean` (any nonzero byte is true).
    get_boolean, set_boolean, "fmi3GetBoolean", "fmi3SetBoolean", fmi3Boolean, Type3::Boolean,
    |v| u8::from(v != 0.0), |v| Ok(f64::from(u8::from(v != 0)))
);

/// A getter or setter of a type no variable of this FMU has: `nValueReferences = 0` only.
///
/// # Safety
/// Standard pointer contract.
unsafe fn absent<E: Exported>(
    c: fmi3Instance,
    call: Call3,
    ty: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, call, |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            match vr.first() {
                None => Ok(Status::Ok),
                Some(&r) => {
                    let what = match inst.slot3(None, r) {
                        Ok(_) => {
                            let l3 = inst.layout3.as_ref().expect("an FMI 3.0 instance");
                            let v = l3.get(r).expect("resolved");
                            format!("'{}', a {} variable", v.name, v.ty.name())
                        }
                        Err(e) => e.message,
                    };
                    Err(Failure::usage(format!(
                        "value reference {r} is {what}; this FMU has no {ty} variables"
                    )))
                }
            }
        })
    }
}

macro_rules! absent {
    ($(#[$doc:meta])* $get:ident, $set:ident, $cget:literal, $cset:literal, $t:ty, $ty:literal) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $get<E: Exported>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            _values: *mut $t,
            _n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { absent::<E>(c, Call3::Get($cget), $ty, vr, nvr) }
        }
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $set<E: Exported>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            _values: *const $t,
            _n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { absent::<E>(c, Call3::Set($cset), $ty, vr, nvr) }
        }
    };
}

absent!(
    /// `fmi3GetFloat32`, `fmi3SetFloat32` (no Float32 variables).
    get_float32, set_float32, "fmi3GetFloat32", "fmi3SetFloat32", fmi3Float32, "Float32"
);
absent!(
    /// `fmi3GetInt8`, `fmi3SetInt8` (no Int8 variables).
    get_int8, set_int8, "fmi3GetInt8", "fmi3SetInt8", fmi3Int8, "Int8"
);
absent!(
    /// `fmi3GetUInt8`, `fmi3SetUInt8` (no UInt8 variables).
    get_uint8, set_uint8, "fmi3GetUInt8", "fmi3SetUInt8", fmi3UInt8, "UInt8"
);
absent!(
    /// `fmi3GetInt16`, `fmi3SetInt16` (no Int16 variables).
    get_int16, set_int16, "fmi3GetInt16", "fmi3SetInt16", fmi3Int16, "Int16"
);
absent!(
    /// `fmi3GetUInt16`, `fmi3SetUInt16` (no UInt16 variables).
    get_uint16, set_uint16, "fmi3GetUInt16", "fmi3SetUInt16", fmi3UInt16, "UInt16"
);
absent!(
    /// `fmi3GetUInt32`, `fmi3SetUInt32` (no UInt32 variables).
    get_uint32, set_uint32, "fmi3GetUInt32", "fmi3SetUInt32", fmi3UInt32, "UInt32"
);
absent!(
    /// `fmi3GetInt64`, `fmi3SetInt64` (no Int64 variables).
    get_int64, set_int64, "fmi3GetInt64", "fmi3SetInt64", fmi3Int64, "Int64"
);
absent!(
    /// `fmi3GetString`, `fmi3SetString` (no String variables).
    get_string, set_string, "fmi3GetString", "fmi3SetString", fmi3String, "String"
);

/// `fmi3GetBinary` (no Binary variables).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_binary<E: Exported>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _sizes: *mut usize,
    _values: *mut fmi3Binary,
    _n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { absent::<E>(c, Call3::Get("fmi3GetBinary"), "Binary", vr, nvr) }
}

/// `fmi3SetBinary` (no Binary variables).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn set_binary<E: Exported>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _sizes: *const usize,
    _values: *const fmi3Binary,
    _n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { absent::<E>(c, Call3::Set("fmi3SetBinary"), "Binary", vr, nvr) }
}

/// `fmi3GetClock`: whether each clock is active (Event Mode).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_clock<E: Exported>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetClock, |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            let values = array_mut(values, nvr, "values")?;
            for (j, &r) in vr.iter().enumerate() {
                values[j] = u8::from(inst.clock_active(r)?);
            }
            Ok(Status::Ok)
        })
    }
}

/// `fmi3SetClock`: activates (or, for a clock that can be deactivated, deactivates) input
/// clocks in Event Mode.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn set_clock<E: Exported>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::SetClock, |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            let values = array(values, nvr, "values")?;
            inst.set_clocks(vr, |j| values[j] != 0)
        })
    }
}

/// `fmi3GetIntervalDecimal`: the period of each clock, `fmi3IntervalChanged` in
/// Initialization Mode and `fmi3IntervalUnchanged` after.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_interval_decimal<E: Exported>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    intervals: *mut fmi3Float64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetClockTiming("fmi3GetIntervalDecimal"), |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            let intervals = array_mut(intervals, nvr, "intervals")?;
            let qualifiers = array_mut(qualifiers, nvr, "qualifiers")?;
            let q = if inst.phase == Phase::InitializationMode {
                fmi3IntervalChanged
            } else {
                fmi3IntervalUnchanged
            };
            for (j, &r) in vr.iter().enumerate() {
                intervals[j] = inst.clock_timing(r)?.period;
                qualifiers[j] = q;
            }
            Ok(Status::Ok)
        })
    }
}

/// `fmi3GetShiftDecimal`: the offset of each clock's first activation.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_shift_decimal<E: Exported>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    shifts: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetClockTiming("fmi3GetShiftDecimal"), |inst| {
            let vr = array(vr, nvr, "valueReferences")?;
            let shifts = array_mut(shifts, nvr, "shifts")?;
            for (j, &r) in vr.iter().enumerate() {
                shifts[j] = inst.clock_timing(r)?.offset;
            }
            Ok(Status::Ok)
        })
    }
}

/// `fmi3GetIntervalFraction` (`supportsFraction = false`: only the decimal functions).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_interval_fraction<E: Exported>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _counters: *mut fmi3UInt64,
    _resolutions: *mut fmi3UInt64,
    _qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetClockTiming("fmi3GetIntervalFraction"), |_| {
            Err(no_fraction())
        })
    }
}

/// `fmi3GetShiftFraction` (`supportsFraction = false`).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_shift_fraction<E: Exported>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _counters: *mut fmi3UInt64,
    _resolutions: *mut fmi3UInt64,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetClockTiming("fmi3GetShiftFraction"), |_| {
            Err(no_fraction())
        })
    }
}

fn no_fraction() -> Failure {
    Failure::usage(
        "the clocks of this FMU have supportsFraction = false: use the Decimal functions",
    )
}

macro_rules! set_timing {
    ($(#[$doc:meta])* $fn_name:ident, $cname:literal, ($($arg:ident: $t:ty),*)) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $fn_name<E: Exported>(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            let _ = ($($arg),*);
            // SAFETY: forwarded; the table refuses the call in every state.
            unsafe { with::<E>(c, Call3::SetClockTiming($cname), |_| Ok(Status::Ok)) }
        }
    };
}

set_timing!(
    /// `fmi3SetIntervalDecimal` (constant clocks: always an error).
    set_interval_decimal, "fmi3SetIntervalDecimal",
    (vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64)
);
set_timing!(
    /// `fmi3SetShiftDecimal` (constant clocks: always an error).
    set_shift_decimal, "fmi3SetShiftDecimal",
    (vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64)
);
set_timing!(
    /// `fmi3SetIntervalFraction` (constant clocks: always an error).
    set_interval_fraction, "fmi3SetIntervalFraction",
    (vr: *const fmi3ValueReference, nvr: usize, a: *const fmi3UInt64, b: *const fmi3UInt64)
);
set_timing!(
    /// `fmi3SetShiftFraction` (constant clocks: always an error).
    set_shift_fraction, "fmi3SetShiftFraction",
    (vr: *const fmi3ValueReference, nvr: usize, a: *const fmi3UInt64, b: *const fmi3UInt64)
);

// -------------------------------------------------------------------------------------------
// Dependencies.

/// `fmi3GetNumberOfVariableDependencies`: the initial dependencies before
/// `fmi3ExitInitializationMode`, the runtime ones after (the model structure's).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_number_of_variable_dependencies<E: Exported>(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetNumberOfVariableDependencies, |inst| {
            let deps = inst.dependencies3(vr)?;
            out(n, deps.len(), "nDependencies")?;
            Ok(Status::Ok)
        })
    }
}

/// `fmi3GetVariableDependencies`: per element (1-based element indices of arrays, 0 for
/// scalars; see [`Layout3::element_dependencies`]), kind `fmi3Dependent`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_variable_dependencies<E: Exported>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    element_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_of_independents: *mut usize,
    kinds: *mut fmi3DependencyKind,
    n: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::GetVariableDependencies, |inst| {
            let deps = inst.dependencies3(dependent)?;
            if n != deps.len() {
                return Err(Failure::usage(format!(
                    "nDependencies = {n}, but value reference {dependent} has {} dependencies (fmi3GetNumberOfVariableDependencies)",
                    deps.len()
                )));
            }
            let e1 = array_mut(element_of_dependent, n, "elementIndicesOfDependent")?;
            let ind = array_mut(independents, n, "independents")?;
            let e2 = array_mut(element_of_independents, n, "elementIndicesOfIndependents")?;
            let k = array_mut(kinds, n, "dependencyKinds")?;
            for (j, d) in deps.iter().enumerate() {
                e1[j] = d.element_of_dependent;
                ind[j] = d.independent;
                e2[j] = d.element_of_independent;
                k[j] = fmi3Dependent;
            }
            Ok(Status::Ok)
        })
    }
}

// -------------------------------------------------------------------------------------------
// FMU states.

/// `fmi3GetFMUState`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_fmu_state<E: Exported>(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { with::<E>(c, Call3::GetFmuState, |inst| glue::get_state(inst, s)) }
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn set_fmu_state<E: Exported>(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { with::<E>(c, Call3::SetFmuState, |inst| glue::set_state(inst, s)) }
}

/// `fmi3FreeFMUState` (NULL is a no-op).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn free_fmu_state<E: Exported>(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { with::<E>(c, Call3::FreeFmuState, |_| glue::free_state(s)) }
}

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn serialized_fmu_state_size<E: Exported>(
    c: fmi3Instance,
    s: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::SerializedFmuStateSize, |_| {
            glue::state_size(s, size)
        })
    }
}

/// `fmi3SerializeFMUState`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn serialize_fmu_state<E: Exported>(
    c: fmi3Instance,
    s: fmi3FMUState,
    buf: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::SerializeFmuState, |_| {
            glue::serialize(s, buf, size)
        })
    }
}

/// `fmi3DeserializeFMUState`: checks the bytes (magic, version, model, interface, size).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn deserialize_fmu_state<E: Exported>(
    c: fmi3Instance,
    buf: *const fmi3Byte,
    size: usize,
    s: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::DeserializeFmuState, |inst| {
            glue::deserialize(inst, buf, size, s)
        })
    }
}

// -------------------------------------------------------------------------------------------
// Partial derivatives.

/// `fmi3GetDirectionalDerivative`: `sensitivity = J seed`.
///
/// # Safety
/// Standard pointer contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<E: Exported>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let args = (unknowns, n_unknowns, knowns, n_knowns);
    // SAFETY: forwarded.
    unsafe { partial::<E>(c, false, args, seed, n_seed, sensitivity, n_sensitivity) }
}

/// `fmi3GetAdjointDerivative`: `sensitivity = J^T seed`.
///
/// # Safety
/// Standard pointer contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<E: Exported>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let args = (unknowns, n_unknowns, knowns, n_knowns);
    // SAFETY: forwarded.
    unsafe { partial::<E>(c, true, args, seed, n_seed, sensitivity, n_sensitivity) }
}

/// The unknowns and the knowns of a partial-derivative call, as the C arguments.
type Refs = (
    *const fmi3ValueReference,
    usize,
    *const fmi3ValueReference,
    usize,
);

/// Both partial-derivative calls: `J seed`, or `J^T seed` when `adjoint` (the seed then has
/// one value per unknown and the sensitivity one per known).
///
/// # Safety
/// Standard pointer contract.
unsafe fn partial<E: Exported>(
    c: fmi3Instance,
    adjoint: bool,
    (unknowns, n_unknowns, knowns, n_knowns): Refs,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let call = if adjoint {
        Call3::GetAdjointDerivative
    } else {
        Call3::GetDirectionalDerivative
    };
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, call, |inst| {
            let vu = array(unknowns, n_unknowns, "unknowns")?;
            let vk = array(knowns, n_knowns, "knowns")?;
            let ((seed_of, seed_what), (sens_of, sens_what)) = if adjoint {
                ((vu, "nSeed"), (vk, "nSensitivity"))
            } else {
                ((vk, "nSeed"), (vu, "nSensitivity"))
            };
            check_n_values::<E>(inst, seed_of, None, n_seed, seed_what)?;
            check_n_values::<E>(inst, sens_of, None, n_sensitivity, sens_what)?;
            let seed = array(seed, n_seed, "seed")?;
            let sens = array_mut(sensitivity, n_sensitivity, "sensitivity")?;
            let slot = |i: &Inst<E>, r: u32| i.slot3(None, r);
            if adjoint {
                inst.adjoint_derivative_with(vu, vk, slot, seed, sens)
            } else {
                inst.directional_derivative_with(vu, vk, slot, seed, sens)
            }
        })
    }
}

// -------------------------------------------------------------------------------------------
// Model Exchange.

/// `fmi3UpdateDiscreteStates`: one event pass (ME, and CS in Event Mode).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn update_discrete_states<E: Exported>(
    c: fmi3Instance,
    need_update: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_defined: *mut fmi3Boolean,
    next_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, Call3::UpdateDiscreteStates, |inst| {
            for (p, what) in [
                (need_update, "discreteStatesNeedUpdate"),
                (terminate, "terminateSimulation"),
                (nominals_changed, "nominalsOfContinuousStatesChanged"),
                (values_changed, "valuesOfContinuousStatesChanged"),
                (next_defined, "nextEventTimeDefined"),
            ] {
                if p.is_null() {
                    return Err(Failure::usage(format!("{what} is NULL")));
                }
            }
            if next_time.is_null() {
                return Err(Failure::usage("nextEventTime is NULL"));
            }
            let mut ev = EventUpdate::default();
            let status = inst.update_discrete_states(&mut ev)?;
            *need_update = ev.need_more.into();
            *terminate = ev.terminate.into();
            *nominals_changed = fmi3False;
            *values_changed = ev.values_changed.into();
            *next_defined = ev.next_event_time.is_some().into();
            *next_time = ev.next_event_time.unwrap_or(0.0);
            Ok(status)
        })
    }
}

/// `fmi3CompletedIntegratorStep`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn completed_integrator_step<E: Exported>(
    c: fmi3Instance,
    _no_set_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        glue::completed_integrator_step::<E, Call3, fmi3Boolean>(
            c,
            Call3::CompletedIntegratorStep,
            enter_event_mode,
            terminate,
        )
    }
    .into()
}

/// `fmi3SetTime`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn set_time<E: Exported>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { with::<E>(c, Call3::SetTime, |inst| inst.set_time(time)) }
}

/// `fmi3SetContinuousStates`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn set_continuous_states<E: Exported>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    n: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        glue::set_continuous_states::<E, Call3>(
            c,
            Call3::SetContinuousStates,
            x,
            n,
            "continuousStates",
        )
    }
    .into()
}

macro_rules! vector_getter {
    ($(#[$doc:meta])* $fn_name:ident, $call:ident, $method:ident, $what:literal) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard pointer contract.
        pub unsafe fn $fn_name<E: Exported>(
            c: fmi3Instance,
            x: *mut fmi3Float64,
            n: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { glue::get_vector::<E, Call3>(c, Call3::$call, x, n, $what, Inst::<E>::$method) }
                .into()
        }
    };
}

vector_getter!(
    /// `fmi3GetContinuousStateDerivatives`.
    get_continuous_state_derivatives, GetContinuousStateDerivatives, get_derivatives, "derivatives"
);
vector_getter!(
    /// `fmi3GetEventIndicators`.
    get_event_indicators, GetEventIndicators, get_event_indicators, "eventIndicators"
);
vector_getter!(
    /// `fmi3GetContinuousStates`.
    get_continuous_states, GetContinuousStates, get_continuous_states, "continuousStates"
);
vector_getter!(
    /// `fmi3GetNominalsOfContinuousStates`.
    get_nominals_of_continuous_states, GetNominalsOfContinuousStates, get_nominals, "nominals"
);

/// `fmi3GetNumberOfEventIndicators`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_number_of_event_indicators<E: Exported>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        count::<E>(
            c,
            Call3::GetNumberOfEventIndicators,
            n,
            |l| l.nz,
            "nEventIndicators",
        )
    }
}

/// `fmi3GetNumberOfContinuousStates`.
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_number_of_continuous_states<E: Exported>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        count::<E>(
            c,
            Call3::GetNumberOfContinuousStates,
            n,
            |l| l.nc,
            "nContinuousStates",
        )
    }
}

/// The `fmi3GetNumberOf*` calls: a count of the layout through the output `n` (named `what`).
///
/// # Safety
/// Standard pointer contract.
unsafe fn count<E: Exported>(
    c: fmi3Instance,
    call: Call3,
    n: *mut usize,
    of: fn(&Layout) -> usize,
    what: &str,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with::<E>(c, call, |inst| {
            out(n, of(&inst.layout), what)?;
            Ok(Status::Ok)
        })
    }
}

// -------------------------------------------------------------------------------------------
// Co-Simulation.

/// `fmi3GetOutputDerivatives` (`maxOutputDerivativeOrder = 0`: always an error).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn get_output_derivatives<E: Exported>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded; the table refuses the call in every state.
    unsafe { with::<E>(c, Call3::GetOutputDerivatives, |_| Ok(Status::Ok)) }
}

/// `fmi3DoStep`: runs the step (`Instance::do_step3`: without a pause, the same step as
/// `fmi2DoStep`); with an intermediate-update callback, calls it after each integrator step
/// (`intermediate_updates`). The output arguments report how the step ended.
///
/// # Safety
/// Standard pointer contract; the importer does not free the instance inside the callback.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<E: Exported>(
    c: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let outputs = StepOutputs {
        event_handling_needed,
        terminate_simulation,
        early_return,
        last_successful_time,
    };
    let mut paused = None;
    // SAFETY: forwarded.
    let status = unsafe {
        with::<E>(c, Call3::DoStep, |inst| {
            if outputs.any_null() {
                return Err(Failure::usage(
                    "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
                ));
            }
            match inst.do_step3(current_communication_point, communication_step_size)? {
                // Checked non-NULL above (the enclosing `unsafe`).
                StepProgress::Done(o) => outputs.write(o),
                StepProgress::Intermediate(t) => paused = Some(t),
            }
            Ok(Status::Ok)
        })
    };
    match paused {
        None => status,
        // SAFETY: forwarded; the output pointers were checked non-NULL.
        Some(t) => unsafe { intermediate_updates::<E>(c, t, outputs) },
    }
}

/// The output arguments of `fmi3DoStep`.
#[derive(Clone, Copy)]
struct StepOutputs {
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
}

impl StepOutputs {
    fn any_null(&self) -> bool {
        self.event_handling_needed.is_null()
            || self.terminate_simulation.is_null()
            || self.early_return.is_null()
            || self.last_successful_time.is_null()
    }

    /// # Safety
    /// None of the pointers is NULL ([`any_null`](Self::any_null)); each points at a writable
    /// value (FMI contract).
    unsafe fn write(self, o: StepOutcome) {
        // SAFETY: per the contract.
        unsafe {
            *self.event_handling_needed = o.event.into();
            *self.terminate_simulation = o.terminate.into();
            *self.early_return = o.early.into();
            *self.last_successful_time = o.last_time;
        }
    }
}

/// The rest of an `fmi3DoStep` that paused after an integrator step at `t`: calls the
/// importer's intermediate-update callback (the instance in Intermediate Update Mode, no
/// reference to it alive), then resumes the step or returns early when the importer asks,
/// until the step is done.
///
/// # Safety
/// As for [`do_step`]; the output pointers are not NULL.
#[cold]
unsafe fn intermediate_updates<E: Exported>(
    c: fmi3Instance,
    mut t: fmi3Float64,
    outputs: StepOutputs,
) -> fmi3Status {
    loop {
        // SAFETY: the instance is live (contract); no reference to it is alive here.
        let Some(cb) = (unsafe { glue::instance::<E>(c) }).and_then(|inst| {
            inst.phase = Phase::IntermediateUpdateMode;
            inst.intermediate_update
        }) else {
            return fmi3Status::fmi3Error;
        };
        let (mut requested, mut t_early) = (fmi3False, t);
        let can_return_early = {
            // SAFETY: as above.
            let inst = unsafe { glue::instance::<E>(c) };
            inst.is_some_and(|i| i.cs.early_return)
        };
        let called = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: the importer's callback with its environment and valid output
            // pointers; the instance is in Intermediate Update Mode, so any call the
            // importer makes into it meets the call-sequence table.
            unsafe {
                (cb.callback)(
                    cb.env,
                    t,
                    fmi3False,
                    fmi3False,
                    fmi3True,
                    u8::from(can_return_early),
                    &mut requested,
                    &mut t_early,
                )
            }
        }));
        // SAFETY: the instance is live (contract); the callback has returned.
        let Some(inst) = (unsafe { glue::instance::<E>(c) }) else {
            return fmi3Status::fmi3Error;
        };
        if let Err(p) = called {
            inst.phase = Phase::Fatal;
            inst.log.log(
                Status::Fatal,
                "logStatusFatal",
                &format!(
                    "fmi3DoStep: the intermediate-update callback panicked: {}",
                    panic_message(p.as_ref())
                ),
            );
            return fmi3Status::fmi3Fatal;
        }
        inst.phase = Phase::StepComplete;
        let early = requested != 0 && can_return_early;
        let mut progress = None;
        // SAFETY: forwarded.
        let status = unsafe {
            with::<E>(c, Call3::DoStep, |inst| {
                progress = Some(if early {
                    inst.return_early(t_early)?
                } else {
                    inst.continue_step()?
                });
                Ok(Status::Ok)
            })
        };
        match progress {
            None => return status,
            Some(StepProgress::Done(o)) => {
                // SAFETY: not NULL (contract).
                unsafe { outputs.write(o) };
                return fmi3Status::fmi3OK;
            }
            Some(StepProgress::Intermediate(next)) => t = next,
        }
    }
}

/// `fmi3ActivateModelPartition` (no Scheduled Execution: always an error).
///
/// # Safety
/// Standard pointer contract.
pub unsafe fn activate_model_partition<E: Exported>(
    c: fmi3Instance,
    _clock: fmi3ValueReference,
    _time: fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded; the table refuses the call in every state.
    unsafe { with::<E>(c, Call3::ActivateModelPartition, |_| Ok(Status::Ok)) }
}

/// `drakeFmuWriteModelDescription3(resources, path, generationDateAndTime, flags, error,
/// error_len)`: writes the FMI 3.0 model description of the model [`Exported::load`] builds
/// from the resources folder `resources` (NULL for none), in the [`Form3`] of `flags`
/// ([`Form3::flags`]: bit 0 the sample times as clocks, bit 1 the vectors as arrays) with
/// what the model's [`FmuOptions::fmi3`](crate::FmuOptions) asks, to `path` after checking it. Returns 0 on success; else 1, with the
/// message in `error` (or on stderr when `error` is NULL). Used by
/// `drake export --fmi-version 3`.
///
/// # Safety
/// `resources`, `path` and `date` are NULL or NUL-terminated strings; `error` is NULL or
/// points at `error_len` writable bytes.
pub unsafe fn write_model_description<E: Exported>(
    resources: *const c_char,
    path: *const c_char,
    date: *const c_char,
    flags: c_int,
    error: *mut c_char,
    error_len: usize,
) -> c_int {
    // SAFETY: forwarded; same contract.
    unsafe {
        glue::write_description::<E>(
            "drakeFmuWriteModelDescription3",
            resources,
            path,
            date,
            error,
            error_len,
            |layout, sys, options, date| {
                let form = Form3::from_flags(flags).or(options.fmi3);
                let l3 = Layout3::new(layout, sys, form);
                super::description3::model_description_xml(layout, &l3, options, date)
            },
        )
    }
}

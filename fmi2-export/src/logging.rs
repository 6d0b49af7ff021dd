//! Logging to the host: the log categories of FMI 2.0 section 2.2.4 that every FMU of this
//! layer declares, and the one function that calls the host's `fmi2CallbackLogger`. A leaf
//! module (it needs only the `fmi2` types): `description` lists the categories in the XML,
//! `instance` decides what reaches the logger.

// The one unsafe block of this module (the call of the host's logger) says why it is sound.
#![warn(clippy::undocumented_unsafe_blocks)]

use std::ffi::{CStr, CString};

use fmi2::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

/// The log categories every FMU of this layer declares and honors
/// (`fmi2SetDebugLogging`). Names are those suggested by FMI 2.0 section 2.2.4.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Events handled inside fmi2DoStep (spikes, switchings, profile breakpoints)",
    ),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    ("logStatusDiscard", "Calls that return fmi2Discard"),
    (
        "logStatusError",
        "Calls that return fmi2Error (always logged)",
    ),
    (
        "logStatusFatal",
        "Calls that return fmi2Fatal (always logged)",
    ),
    ("logAll", "Every call of the FMI interface"),
];

/// Index of a log category in [`LOG_CATEGORIES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    StatusWarning = 1,
    StatusDiscard = 2,
    StatusError = 3,
    StatusFatal = 4,
    All = 5,
}

impl Category {
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }
}

/// Where the log messages go: the host's logger and its environment pointer.
#[derive(Clone, Copy)]
pub struct Logger {
    pub callback: fmi2CallbackLogger,
    pub environment: fmi2ComponentEnvironment,
}

/// Sends `message` to the host's logger, if it gave one.
pub(crate) fn emit(
    logger: &Logger,
    instance_name: &CStr,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(callback) = logger.callback else {
        return;
    };
    // The logger's message is a printf format: double every '%' so the text comes through as
    // written, and drop NULs, which would cut it short.
    let text: String = message
        .chars()
        .filter(|&c| c != '\0')
        .collect::<String>()
        .replace('%', "%%");
    let Ok(text) = CString::new(text) else { return };
    let Ok(cat) = CString::new(category) else {
        return;
    };
    // SAFETY: the host gave this callback at fmi2Instantiate for exactly this use; every
    // pointer passed lives for the duration of the call, and the format has no conversion
    // left, so no variadic argument is read.
    unsafe {
        callback(
            logger.environment,
            instance_name.as_ptr(),
            status.into(),
            cat.as_ptr(),
            text.as_ptr(),
        )
    };
}

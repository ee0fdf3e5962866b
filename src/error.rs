//! Errors a user can cause or meet. Each message says what was found and what is allowed, so the
//! command line can print it as it is.

/// Everything that can go wrong in the library, one variant per cause.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A setting outside the range where the estimator or the simulator is defined.
    #[error("invalid {name} = {value}: {allowed}")]
    InvalidSetting {
        name: &'static str,
        value: String,
        allowed: String,
    },
    /// An example name that is not one of the paper's presets.
    #[error("unknown example '{0}': expected one of ex1, ex2, ex3, ex4, ex5, ex6, va")]
    UnknownExample(String),
    /// Measurements or impacts given out of time order to a streaming observer.
    #[error("{what} at t = {t_s} s is not after the observer's time {state_t_s} s: feed measurements and impacts in time order")]
    OutOfOrder {
        what: &'static str,
        t_s: f64,
        state_t_s: f64,
    },
    /// A measurement or impact that does not fit the observer it was given to.
    #[error("{0}")]
    Mismatch(String),
    /// An audio file or stream that cannot be used.
    #[error("{path}: {message}")]
    Audio { path: String, message: String },
    /// A video file or stream that cannot be used.
    #[error("{path}: {message}")]
    Video { path: String, message: String },
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A settings file (`ricochet.toml`, `experiment.toml`) or experiment folder that cannot be used.
    #[error("{path}: {message}")]
    Config { path: String, message: String },
    /// A recording that cannot give an estimate (too few impacts, no ball, degenerate impacts).
    #[error("{0}")]
    Analysis(String),
    /// An analysis that finished and wrote its outputs, but whose result physics or the data
    /// call into doubt (exit code 3, so that scripts can tell).
    #[error("the result is doubtful: {0}")]
    Doubtful(String),
    /// Slurm refused a submission, or its commands are missing.
    #[error("Slurm: {0}")]
    Slurm(String),
    /// A figure could not be drawn.
    #[error("cannot draw figure {path}: {message}")]
    Figure { path: String, message: String },
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// A number as a user would write it: plain in the everyday range, in exponent form outside it.
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidSetting`].
    pub fn invalid(name: &'static str, value: impl ToString, allowed: impl Into<String>) -> Self {
        Error::InvalidSetting {
            name,
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

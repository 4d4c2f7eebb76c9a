//! The one error type of explore. The core crates' errors pass through as they are;
//! explore's own are a bad option or input (`Invalid`), a file it cannot read or write,
//! and the step that was under way when something below failed (`While`, which keeps
//! the cause as its source, so the binary's `{:#}` through anyhow, and [`Error::chain`],
//! print `step: cause`).

/// Everything explore can fail on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Eda(#[from] eda::Error),
    #[error(transparent)]
    Model(#[from] hwmodel::Error),
    #[error(transparent)]
    Rtl(#[from] rtlgen::Error),
    #[error(transparent)]
    Scene(#[from] scene::SceneError),
    /// A failure explore itself found: an option, a config or an input it cannot use, or
    /// a check that did not hold (a reading that disagrees); the message says which.
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Toml(#[from] toml_edit::TomlError),
    #[error(transparent)]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// A number in an option or a file that does not parse.
    #[error(transparent)]
    ParseInt(#[from] std::num::ParseIntError),
    #[error(transparent)]
    ParseFloat(#[from] std::num::ParseFloatError),
    /// Writing a report into a `String` (which does not fail in practice).
    #[error(transparent)]
    Fmt(#[from] std::fmt::Error),
    /// The chart drawer failed.
    #[error("drawing a chart")]
    Chart(#[from] crate::ChartError),
    /// The step under way when `source` failed.
    #[error("{what}")]
    While {
        what: String,
        #[source]
        source: Box<Error>,
    },
}

impl Error {
    /// The message and every cause below it, `step: cause: …`, as `anyhow`'s `{:#}` prints
    /// a chain (`{:#}` on this type prints the top message only).
    pub fn chain(&self) -> String {
        let mut s = self.to_string();
        let mut e: &dyn std::error::Error = self;
        while let Some(c) = e.source() {
            s.push_str(": ");
            s.push_str(&c.to_string());
            e = c;
        }
        s
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The step under way, on a failure: `anyhow`'s `context`, kept typed.
pub trait Context<T> {
    fn context(self, what: impl std::fmt::Display) -> Result<T>;
    fn with_context<D: std::fmt::Display>(self, what: impl FnOnce() -> D) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, what: impl std::fmt::Display) -> Result<T> {
        self.map_err(|e| Error::While {
            what: what.to_string(),
            source: Box::new(e.into()),
        })
    }
    fn with_context<D: std::fmt::Display>(self, what: impl FnOnce() -> D) -> Result<T> {
        self.map_err(|e| Error::While {
            what: what().to_string(),
            source: Box::new(e.into()),
        })
    }
}

/// A missing value is an invalid input, described by `what`.
impl<T> Context<T> for Option<T> {
    fn context(self, what: impl std::fmt::Display) -> Result<T> {
        self.ok_or_else(|| Error::Invalid(what.to_string()))
    }
    fn with_context<D: std::fmt::Display>(self, what: impl FnOnce() -> D) -> Result<T> {
        self.ok_or_else(|| Error::Invalid(what().to_string()))
    }
}

/// Return an [`Error::Invalid`] with a formatted message.
macro_rules! bail {
    ($($t:tt)*) => {
        return Err($crate::error::Error::Invalid(format!($($t)*)))
    };
}

/// [`bail!`] unless the condition holds.
macro_rules! ensure {
    ($cond:expr, $($t:tt)*) => {
        if !$cond {
            $crate::error::bail!($($t)*);
        }
    };
}

pub(crate) use {bail, ensure};

use std::path::PathBuf;

/// A frame file that cannot be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    /// Creating, writing or reading a file failed.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file or directory.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// vtkio could not write the PolyData file.
    #[error("{}: cannot write VTK: {message}", file.display())]
    Vtk {
        /// The file.
        file: PathBuf,
        /// vtkio's message.
        message: String,
    },
    /// VTK frames were asked for, but `stiff` was built without its feature `vtk`.
    #[error("VTK frames need stiff's feature `vtk` (stiff = {{ features = [\"vtk\"] }})")]
    VtkDisabled,
    /// A file does not have the expected layout.
    #[error("{}:{line}: {message}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was expected.
        message: String,
    },
}

impl FrameError {
    pub(crate) fn io(file: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| Self::Io { file: file.to_path_buf(), source }
    }

    pub(crate) fn parse(file: &std::path::Path, line: usize, message: impl Into<String>) -> Self {
        Self::Parse { file: file.to_path_buf(), line, message: message.into() }
    }
}

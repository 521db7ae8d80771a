//! [`BadInput`]: whether an error is the user's input's fault (a malformed file, an output the
//! request cannot have) or the machine's (a GPU that fails, a disk that is full). The CLI exits
//! 2 for the first and 1 for the second, through one conversion (`main.rs`, `Failure`).

/// Whether the input, not the machine, is at fault.
pub trait BadInput {
    /// True when the input (the files, the arguments) is at fault.
    fn is_bad_input(&self) -> bool;
}

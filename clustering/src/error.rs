//! Typed errors for partitioner construction, partitioning and layout validation.

use thiserror::Error;

/// Errors raised when building or running a partitioner.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PartitionError {
    /// The workgroup size is zero or not a power of two.
    #[error("invalid workgroup size {value}: expected a power of two >= 1")]
    InvalidWorkgroup {
        /// The rejected value.
        value: usize,
    },
    /// A builder parameter is out of range.
    #[error("invalid parameter `{name}` = {value}: expected {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: String,
        /// The rejected value, formatted.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
    /// No hitpoints were given.
    #[error("no hitpoints to partition")]
    EmptyInput,
    /// More hitpoints than a `u32` slot index can address.
    #[error("too many hitpoints: {count} (at most {max})")]
    TooManySites {
        /// Number of sites given.
        count: usize,
        /// Largest supported number.
        max: usize,
    },
    /// A hitpoint has a non-finite position or a negative / non-finite radius.
    #[error("invalid hitpoint {index}: {reason}")]
    InvalidSite {
        /// Hitpoint index.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The registry has no partitioner of that name.
    #[error("unknown partitioner `{name}`; valid names: {} (each also as NAME+packets)", valid.join(", "))]
    UnknownPartitioner {
        /// The requested name.
        name: String,
        /// The registered names.
        valid: Vec<String>,
    },
    /// A backend library (linfa) failed.
    #[error("backend error: {0}")]
    Backend(String),
    /// The produced layout failed validation (a bug in the partitioner).
    #[error("partitioner produced an invalid layout: {0}")]
    InvalidLayout(#[from] LayoutError),
}

/// Why a [`crate::WorkgroupLayout`] is not a valid layout for a set of sites.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LayoutError {
    /// The workgroup size is zero.
    #[error("workgroup size is zero")]
    ZeroWorkgroup,
    /// `slots.len()` is not a multiple of the workgroup size.
    #[error("{len} slots is not a multiple of workgroup {workgroup}")]
    SlotCount {
        /// Number of slots.
        len: usize,
        /// Workgroup size.
        workgroup: usize,
    },
    /// `groups.len()` differs from `slots.len() / workgroup`.
    #[error("{groups} groups but {expected} workgroups of slots")]
    GroupCount {
        /// Number of groups.
        groups: usize,
        /// Expected number of groups.
        expected: usize,
    },
    /// A group's `first_slot` or `real` count is inconsistent.
    #[error("group {group}: first_slot {first_slot} / real {real} inconsistent")]
    GroupHeader {
        /// Group index.
        group: usize,
        /// Its first slot.
        first_slot: usize,
        /// Its real count.
        real: usize,
    },
    /// A filler inside the real part, or a hitpoint in the padding.
    #[error("group {group}: slot {slot} breaks the real-then-filler order")]
    FillerOrder {
        /// Group index.
        group: usize,
        /// Slot index.
        slot: usize,
    },
    /// A slot names a hitpoint index that does not exist.
    #[error("slot {slot} holds out-of-range hitpoint {index}")]
    IndexOutOfRange {
        /// Slot index.
        slot: usize,
        /// The hitpoint index.
        index: u32,
    },
    /// A hitpoint appears in more than one slot.
    #[error("hitpoint {index} appears more than once")]
    Duplicate {
        /// The hitpoint index.
        index: u32,
    },
    /// A hitpoint appears in no slot.
    #[error("hitpoint {index} is missing from the layout")]
    Missing {
        /// The hitpoint index.
        index: u32,
    },
    /// A group mixes objects or its hitpoints are not on the group's object.
    #[error("group {group} (object {expected}) holds hitpoint {index} of object {found}")]
    MixedObjects {
        /// Group index.
        group: usize,
        /// Hitpoint index.
        index: u32,
        /// The group's object.
        expected: u32,
        /// The hitpoint's object.
        found: u32,
    },
}

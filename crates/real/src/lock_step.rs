//! A virtual cell's lock-step (ours; no real controller speaks it): the controller's clock
//! moves only as the host reads, so a run through the network is the same run every time.
//! The host acknowledges each data package it is done with — after any order it sent on
//! seeing it — and the virtual controller sends the next only then; each package also says
//! how many skin samples the cell has published to its newest subscriber, and the host reads
//! the package only once it has received as many. A real controller streams whatever the
//! host does: on one, lock-step only writes an input register nobody reads.

/// The input register the host acknowledges packages in: how many of this session's it is
/// done with.
pub const ACK_FIELDS: [&str; 1] = ["input_int_register_27"];

/// The output register that counts the skin samples published to the newest subscriber
/// before this package.
pub const SKIN_COUNT_FIELD: &str = "output_int_register_26";

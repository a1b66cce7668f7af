//! The real cell, as its controllers speak: the UR controller's RTDE protocol (port 30004:
//! the codec `rtde`, the controller's field table `rtde_fields`, the host's session
//! `rtde_client` with its reader thread, and the controller's side `rtde_server` for a
//! virtual cell), its dashboard server (port 29999, `dashboard`), the RG6's Modbus
//! registers (`rg6`), its link (`rg6_link`) and a Modbus server for a virtual one
//! (`modbus_server`); the register protocol of our program on the controller (`program`) and
//! `robot::RealRobot`, the method's `Robot` over RTDE and that program; the skin's pressures
//! through a `skin::SkinSource`, over ROS 1's TCPROS (`tcpros`) or replayed; a recording's
//! tap on the cell (`tap`); the cell file that says
//! where each device is and links them all (`cell`). The protocol facts and
//! their sources are in `docs/real-cell.md`.

pub mod cell;
pub mod dashboard;
pub mod dashboard_client;
pub mod dashboard_server;
pub mod dry_run;
pub mod frames;
pub mod lock_step;
pub mod modbus_server;
pub mod program;
pub mod rg6;
pub mod rg6_link;
pub mod robot;
pub mod ros1;
pub mod rtde;
pub mod rtde_client;
pub mod rtde_fields;
pub mod rtde_server;
pub mod skin;
pub mod tap;
pub mod tcpros;
pub mod xmlrpc;

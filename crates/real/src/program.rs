//! The register protocol between the host and the program that moves the arm on the
//! controller: an order written to RTDE input registers, the program's report read from output
//! registers. Ours (UR leaves register use to the program); the upper range (24 on) leaves
//! 0–23 to fieldbuses and other clients, as ur_rtde's `FLAG_UPPER_RANGE_REGISTERS` does.
//! `docs/real-cell.md`, "The program's registers", lists them.

use crate::rtde::Value;

/// What the host asks the program for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// A joint move to `target` (rad), the leading joint at `speed` (rad/s) and `accel`.
    Joints { target: [f64; 6] },
    /// A tool move in a straight line to `target` (x, y, z in m, rotation vector in rad).
    Linear { target: [f64; 6] },
}

/// A force the program watches during a motion: the mean of `window_samples` wrist samples
/// above `threshold_n` stops the arm — its component against `motion_direction` when given,
/// else its magnitude (`hardware::StopWhen::force_against`, `force_above`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceWatch {
    pub threshold_n: f64,
    pub window_samples: u32,
    pub motion_direction: Option<[f64; 3]>,
}

/// An order: a motion with its speed, acceleration and force watch, or a stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    Move {
        motion: Motion,
        speed: f64,
        accel: f64,
        watch: Option<ForceWatch>,
    },
    Stop,
}

/// How the order in hand stands, as the program reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderState {
    Idle,
    Moving,
    Done,
    StoppedByForce,
    Stopped,
    Refused,
}

impl OrderState {
    const CODES: [(OrderState, i32); 6] = [
        (OrderState::Idle, 0),
        (OrderState::Moving, 1),
        (OrderState::Done, 2),
        (OrderState::StoppedByForce, 3),
        (OrderState::Stopped, 4),
        (OrderState::Refused, 5),
    ];

    pub fn code(self) -> i32 {
        OrderState::CODES
            .iter()
            .find(|(s, _)| *s == self)
            .map(|(_, c)| *c)
            .expect("every state has a code")
    }

    pub fn from_code(code: i32) -> Option<OrderState> {
        OrderState::CODES
            .iter()
            .find(|(_, c)| *c == code)
            .map(|(s, _)| *s)
    }
}

/// The program's report: the order it holds (by sequence number), how it stands, and for a
/// force stop, the mean that latched it (in the controller's base) and the controller time it
/// did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    pub sequence: i32,
    pub state: OrderState,
    pub latched_force_n: [f64; 3],
    pub latched_time_s: f64,
}

/// The input registers an order is written to, in order.
pub const ORDER_FIELDS: [&str; 15] = [
    "input_int_register_24",
    "input_int_register_25",
    "input_double_register_24",
    "input_double_register_25",
    "input_double_register_26",
    "input_double_register_27",
    "input_double_register_28",
    "input_double_register_29",
    "input_double_register_30",
    "input_double_register_31",
    "input_double_register_32",
    "input_double_register_33",
    "input_double_register_34",
    "input_double_register_35",
    "input_double_register_36",
];

/// The output registers the program reports in, in order.
/// The host's heartbeat: a counter it writes every [`HEARTBEAT_PERIOD`]. The program stops
/// the arm when the count has not changed for [`WATCHDOG`] while an order moves it.
pub const HEARTBEAT_FIELDS: [&str; 1] = ["input_int_register_26"];
/// Five beats a watchdog period: a beat or two lost to a busy host does not stop the arm.
pub const HEARTBEAT_PERIOD: std::time::Duration = std::time::Duration::from_millis(20);
/// Ours: a host quiet for this long stops the arm — within 0.1 s, as ur_rtde's default
/// watchdog (10 Hz) does.
pub const WATCHDOG: std::time::Duration = std::time::Duration::from_millis(100);

pub const REPORT_FIELDS: [&str; 6] = [
    "output_int_register_24",
    "output_int_register_25",
    "output_double_register_24",
    "output_double_register_25",
    "output_double_register_26",
    "output_double_register_27",
];

const KIND_JOINTS: i32 = 1;
const KIND_LINEAR: i32 = 2;
const KIND_STOP: i32 = 3;

impl Order {
    /// The order's register values ([`ORDER_FIELDS`]), numbered `sequence`: the program takes
    /// an order when its number changes.
    pub fn registers(&self, sequence: i32) -> Vec<Value> {
        let (kind, target, speed, accel, watch) = match *self {
            Order::Move {
                motion,
                speed,
                accel,
                watch,
            } => {
                let (kind, target) = match motion {
                    Motion::Joints { target } => (KIND_JOINTS, target),
                    Motion::Linear { target } => (KIND_LINEAR, target),
                };
                (kind, target, speed, accel, watch)
            }
            Order::Stop => (KIND_STOP, [0.0; 6], 0.0, 0.0, None),
        };
        let (threshold, window, direction) = watch.map_or((0.0, 0.0, [0.0; 3]), |w| {
            (
                w.threshold_n,
                f64::from(w.window_samples),
                w.motion_direction.unwrap_or([0.0; 3]),
            )
        });
        let mut values = vec![Value::Int32(sequence), Value::Int32(kind)];
        values.extend(target.iter().map(|&v| Value::Double(v)));
        values.extend([speed, accel, threshold, window].map(Value::Double));
        values.extend(direction.iter().map(|&v| Value::Double(v)));
        values
    }

    /// The order and its number from the registers, as the program (or a virtual cell)
    /// reads them; `None` for no order.
    pub fn from_registers(values: &[Value]) -> Option<(i32, Order)> {
        let int = |i: usize| match values.get(i) {
            Some(Value::Int32(v)) => Some(*v),
            _ => None,
        };
        let double = |i: usize| match values.get(i) {
            Some(Value::Double(v)) => Some(*v),
            _ => None,
        };
        let (sequence, kind) = (int(0)?, int(1)?);
        let doubles: Vec<f64> = (2..ORDER_FIELDS.len()).map(double).collect::<Option<_>>()?;
        let target: [f64; 6] = doubles[..6].try_into().expect("six targets");
        let (speed, accel, threshold, window) = (doubles[6], doubles[7], doubles[8], doubles[9]);
        let direction: [f64; 3] = doubles[10..13].try_into().expect("three axes");
        let watch = (threshold > 0.0).then_some(ForceWatch {
            threshold_n: threshold,
            window_samples: window.max(1.0) as u32,
            motion_direction: (direction != [0.0; 3]).then_some(direction),
        });
        let motion = match kind {
            KIND_JOINTS => Motion::Joints { target },
            KIND_LINEAR => Motion::Linear { target },
            KIND_STOP => return Some((sequence, Order::Stop)),
            // 0, no order yet, or a kind this protocol does not have.
            _ => return None,
        };
        Some((
            sequence,
            Order::Move {
                motion,
                speed,
                accel,
                watch,
            },
        ))
    }
}

impl Report {
    /// The report's register values ([`REPORT_FIELDS`]).
    pub fn registers(&self) -> Vec<Value> {
        let [x, y, z] = self.latched_force_n;
        vec![
            Value::Int32(self.sequence),
            Value::Int32(self.state.code()),
            Value::Double(x),
            Value::Double(y),
            Value::Double(z),
            Value::Double(self.latched_time_s),
        ]
    }

    /// The report from the output registers; `None` if they do not hold one.
    pub fn from_registers(values: &[Value]) -> Option<Report> {
        match values {
            [
                Value::Int32(sequence),
                Value::Int32(state),
                Value::Double(x),
                Value::Double(y),
                Value::Double(z),
                Value::Double(time),
            ] => Some(Report {
                sequence: *sequence,
                state: OrderState::from_code(*state)?,
                latched_force_n: [*x, *y, *z],
                latched_time_s: *time,
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rtde::FieldType;
    use crate::rtde_fields::field_type;

    /// The type a register's name says.
    fn register_type(name: &str) -> FieldType {
        if name.contains("_int_register_") {
            FieldType::Int32
        } else {
            FieldType::Double
        }
    }

    #[test]
    fn orders_and_reports_read_back_from_their_registers() {
        let orders = [
            Order::Move {
                motion: Motion::Joints {
                    target: [1.0, -1.5, 1.2, -1.2, -1.5, 0.3],
                },
                speed: 1.05,
                accel: 1.4,
                watch: None,
            },
            Order::Move {
                motion: Motion::Linear {
                    target: [0.1, 0.6, 0.04, 3.0, 0.5, 0.0],
                },
                speed: 0.05,
                accel: 1.2,
                watch: Some(ForceWatch {
                    threshold_n: 3.0,
                    window_samples: 25,
                    motion_direction: Some([0.0, -1.0, 0.0]),
                }),
            },
            Order::Stop,
        ];
        for (n, order) in orders.iter().enumerate() {
            let registers = order.registers(n as i32 + 7);
            assert_eq!(registers.len(), ORDER_FIELDS.len());
            assert_eq!(
                Order::from_registers(&registers),
                Some((n as i32 + 7, *order))
            );
        }
        // The registers are the controller's, with the types it gives them.
        for name in ORDER_FIELDS.iter().chain(&REPORT_FIELDS) {
            assert_eq!(field_type(name), Some(register_type(name)), "{name}");
        }
        let zeros: Vec<Value> = ORDER_FIELDS
            .iter()
            .map(|n| Value::zero(register_type(n)))
            .collect();
        assert_eq!(Order::from_registers(&zeros), None, "no order at start");
        let report = Report {
            sequence: 8,
            state: OrderState::StoppedByForce,
            latched_force_n: [0.5, -3.4, 0.2],
            latched_time_s: 61.25,
        };
        assert_eq!(Report::from_registers(&report.registers()), Some(report));
        assert_eq!(Report::from_registers(&[Value::Int32(1)]), None);
    }
}

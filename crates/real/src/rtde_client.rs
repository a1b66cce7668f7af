//! The host's side of RTDE: connect, set up the recipes the way UR's clients do (protocol 2,
//! the controller's version, the outputs at a rate, the inputs, start), then one reader
//! thread that drains every data package into a ring of the newest samples keyed on the
//! controller's clock — the controller disconnects a client that stops reading
//! (`docs/real-cell.md`, "RTDE").

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::rtde::{
    ControllerVersion, PROTOCOL_VERSION, Package, PackageReader, PackageType, Recipe, RtdeError,
    Value, accepted, request,
};

/// Samples the ring keeps: two seconds at 500 Hz.
const RING_SAMPLES: usize = 1000;

/// The link to the controller failed, or the controller refused the session.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("the RTDE link: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Rtde(#[from] RtdeError),
    #[error("the controller refused RTDE {0}")]
    Refused(&'static str),
    #[error("the output recipe must hold `timestamp`, the controller's clock")]
    NoTimestamp,
    #[error("no RTDE data for {0:?}: the link is lost")]
    Silent(Duration),
    #[error("the RTDE link closed: {0}")]
    Closed(String),
}

/// One data package of the output recipe.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The controller's clock.
    pub time_s: f64,
    pub values: Vec<Value>,
    /// The package's place in the session, from 0.
    pub index: u64,
}

#[derive(Default)]
struct Ring {
    samples: VecDeque<Sample>,
    /// Why the reader stopped, once it did.
    closed: Option<String>,
}

/// Told of every sample as it arrives, in the reader's thread (a recording's tap).
pub type SampleListener = Box<dyn FnMut(&Sample) + Send>;

struct Shared {
    ring: Mutex<Ring>,
    arrived: Condvar,
    listener: Mutex<Option<SampleListener>>,
}

/// A started RTDE session.
pub struct RtdeClient {
    /// Shared with the heartbeat's thread: one package written at a time.
    writer: Arc<Mutex<TcpStream>>,
    /// Set when the client goes: the heartbeat stops.
    leaving: Arc<AtomicBool>,
    pub version: ControllerVersion,
    pub outputs: Recipe,
    pub inputs: Vec<Recipe>,
    shared: Arc<Shared>,
    reader: Option<JoinHandle<()>>,
}

impl RtdeClient {
    /// Sets up `outputs` (which must hold `timestamp`) at up to `frequency_hz` and each of
    /// `inputs`, and starts the stream.
    pub fn connect(
        address: SocketAddr,
        frequency_hz: f64,
        outputs: &[&str],
        inputs: &[&[&str]],
        timeout: Duration,
    ) -> Result<RtdeClient, ClientError> {
        let timestamp_at = outputs
            .iter()
            .position(|n| *n == "timestamp")
            .ok_or(ClientError::NoTimestamp)?;
        let mut stream = TcpStream::connect_timeout(&address, timeout)?;
        stream.set_nodelay(true)?;
        stream.set_read_timeout(Some(timeout))?;
        let mut reader = PackageReader::default();
        let mut ask = |package: Package| exchange(&mut stream, &mut reader, package);
        if !accepted(
            PackageType::RequestProtocolVersion,
            &ask(request::protocol_version(PROTOCOL_VERSION))?.payload,
        )? {
            return Err(ClientError::Refused("protocol version 2"));
        }
        let version = ControllerVersion::decode(&ask(request::controller_version())?.payload)?;
        let rate_hz = frequency_hz.min(version.max_frequency_hz());
        let reply = ask(request::setup_outputs(rate_hz, outputs))?;
        let outputs = Recipe::from_reply(outputs, &reply.payload)?;
        let inputs = inputs
            .iter()
            .map(|names| {
                let reply = ask(request::setup_inputs(names))?;
                Ok(Recipe::from_reply(names, &reply.payload)?)
            })
            .collect::<Result<Vec<_>, ClientError>>()?;
        if !accepted(PackageType::Start, &ask(request::start())?.payload)? {
            return Err(ClientError::Refused("start"));
        }
        let shared = Arc::new(Shared {
            ring: Mutex::new(Ring::default()),
            arrived: Condvar::new(),
            listener: Mutex::new(None),
        });
        let read_side = stream.try_clone()?;
        let reader_shared = Arc::clone(&shared);
        let recipe = outputs.clone();
        let reader = std::thread::spawn(move || {
            drain(read_side, reader, recipe, timestamp_at, &reader_shared)
        });
        Ok(RtdeClient {
            writer: Arc::new(Mutex::new(stream)),
            leaving: Arc::new(AtomicBool::new(false)),
            version,
            outputs,
            inputs,
            shared,
            reader: Some(reader),
        })
    }

    /// The newest sample, if one has come.
    pub fn latest(&self) -> Option<Sample> {
        self.ring().samples.back().cloned()
    }

    /// The first sample after the controller's `time_s`, waiting at most `timeout` for it.
    pub fn sample_after(&self, time_s: f64, timeout: Duration) -> Result<Sample, ClientError> {
        let deadline = Instant::now() + timeout;
        let mut ring = self.ring();
        loop {
            if let Some(sample) = ring.samples.iter().find(|s| s.time_s > time_s) {
                return Ok(sample.clone());
            }
            if let Some(why) = &ring.closed {
                return Err(ClientError::Closed(why.clone()));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(ClientError::Silent(timeout));
            }
            ring = self
                .shared
                .arrived
                .wait_timeout(ring, left)
                .map(|(guard, _)| guard)
                .unwrap_or_else(|poisoned| poisoned.into_inner().0);
        }
    }

    /// From now on every sample, as it arrives, also to `listener` (none is missed, however
    /// long the ring's reader waits).
    pub fn on_sample(&self, listener: SampleListener) {
        *self
            .shared
            .listener
            .lock()
            .unwrap_or_else(|p| p.into_inner()) = Some(listener);
    }

    /// `values` to input recipe `index` (in the order of `connect`'s `inputs`).
    pub fn send(&mut self, index: usize, values: &[Value]) -> Result<(), ClientError> {
        let package = self.inputs[index].pack(values)?;
        write_package(&self.writer, &package.encode()?)?;
        Ok(())
    }

    /// From now until the client goes, a counter to the one-field input recipe `index` every
    /// `period`: the controller's program stops the arm when the count stops (its watchdog).
    pub fn keep_alive(&self, index: usize, period: Duration) {
        let recipe = self.inputs[index].clone();
        let writer = Arc::clone(&self.writer);
        let leaving = Arc::clone(&self.leaving);
        std::thread::spawn(move || {
            let mut beat: i32 = 0;
            while !leaving.load(Ordering::Relaxed) {
                beat = beat.wrapping_add(1);
                let sent = recipe
                    .pack(&[Value::Int32(beat)])
                    .and_then(|p| p.encode())
                    .map_err(ClientError::from)
                    .and_then(|bytes| Ok(write_package(&writer, &bytes)?));
                if sent.is_err() {
                    return;
                }
                std::thread::sleep(period);
            }
        });
    }

    /// A field of a sample by its name.
    pub fn field(&self, sample: &Sample, name: &str) -> Option<Value> {
        self.outputs.value(sample, name)
    }

    fn ring(&self) -> std::sync::MutexGuard<'_, Ring> {
        self.shared
            .ring
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

fn write_package(writer: &Mutex<TcpStream>, bytes: &[u8]) -> std::io::Result<()> {
    writer
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .write_all(bytes)
}

impl Drop for RtdeClient {
    fn drop(&mut self) {
        self.leaving.store(true, Ordering::Relaxed);
        let _ = write_package(&self.writer, &request::pause().encode().unwrap_or_default());
        let _ = self
            .writer
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .shutdown(std::net::Shutdown::Both);
        if let Some(reader) = self.reader.take() {
            let _ = reader.join();
        }
    }
}

/// Sends `package` and reads until its reply comes (data packages in between are dropped:
/// nothing streams before the start).
fn exchange(
    stream: &mut TcpStream,
    reader: &mut PackageReader,
    package: Package,
) -> Result<Package, ClientError> {
    stream.write_all(&package.encode()?)?;
    let mut buffer = [0u8; 4096];
    loop {
        while let Some(reply) = reader.next_package() {
            let reply = reply?;
            if reply.kind == package.kind {
                return Ok(reply);
            }
        }
        let n = stream.read(&mut buffer)?;
        if n == 0 {
            return Err(ClientError::Closed("during the setup".into()));
        }
        reader.push(&buffer[..n]);
    }
}

/// The reader thread: every data package into the ring, until the link ends.
fn drain(
    mut stream: TcpStream,
    mut reader: PackageReader,
    recipe: Recipe,
    timestamp_at: usize,
    shared: &Shared,
) {
    let mut buffer = [0u8; 8192];
    let mut received: u64 = 0;
    let why = loop {
        // What the reader holds first: the setup's last read may have brought the first data
        // packages with the start's reply (a lock-stepped controller sends no more until the
        // host has seen them).
        match take_samples(&mut reader, &recipe, timestamp_at, &mut received) {
            Ok(fresh) => publish(shared, fresh),
            Err(why) => break why,
        }
        match stream.read(&mut buffer) {
            Ok(0) => break "the controller closed the connection".to_string(),
            Ok(n) => reader.push(&buffer[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => break e.to_string(),
        }
    };
    close(shared, why);
}

/// Every whole data package `reader` holds, as samples numbered on from `received`.
fn take_samples(
    reader: &mut PackageReader,
    recipe: &Recipe,
    timestamp_at: usize,
    received: &mut u64,
) -> Result<Vec<Sample>, String> {
    let mut fresh = Vec::new();
    while let Some(package) = reader.next_package() {
        let package = package.map_err(|e| e.to_string())?;
        if package.kind != PackageType::DataPackage {
            continue;
        }
        let values = recipe.unpack(&package.payload).map_err(|e| e.to_string())?;
        let time_s = match values[timestamp_at] {
            Value::Double(t) => t,
            _ => f64::NAN,
        };
        fresh.push(Sample {
            time_s,
            values,
            index: *received,
        });
        *received += 1;
    }
    Ok(fresh)
}

/// `fresh` samples to the listener, then into the ring for whoever waits.
fn publish(shared: &Shared, fresh: Vec<Sample>) {
    if fresh.is_empty() {
        return;
    }
    if let Some(listener) = shared
        .listener
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .as_mut()
    {
        fresh.iter().for_each(listener);
    }
    let mut ring = shared.ring.lock().unwrap_or_else(|p| p.into_inner());
    ring.samples.extend(fresh);
    let excess = ring.samples.len().saturating_sub(RING_SAMPLES);
    ring.samples.drain(..excess);
    shared.arrived.notify_all();
}

fn close(shared: &Shared, why: String) {
    let mut ring = shared.ring.lock().unwrap_or_else(|p| p.into_inner());
    ring.closed = Some(why);
    shared.arrived.notify_all();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rtde::FieldType;
    use crate::rtde_server::{CONTROLLER_VERSION, Pace, State, serve};
    use std::net::TcpListener;

    struct Arm;

    impl State for Arm {
        fn value(&mut self, name: &str, kind: FieldType, time_s: f64) -> Value {
            match name {
                "timestamp" => Value::Double(time_s),
                "actual_q" => Value::Vector6d([0.5; 6]),
                _ => Value::zero(kind),
            }
        }
    }

    /// A virtual controller on a free port, serving one client.
    fn controller() -> (SocketAddr, JoinHandle<()>) {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let address = listener.local_addr().unwrap();
        let version = CONTROLLER_VERSION;
        let server = std::thread::spawn(move || {
            let (stream, _) = listener.accept().unwrap();
            let _ = serve(stream, version, &mut Arm, Pace::REAL_TIME);
        });
        (address, server)
    }

    #[test]
    fn a_data_package_that_came_with_the_start_s_reply_is_not_held_back() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let address = listener.local_addr().unwrap();
        // A controller that answers the setup, then sends the start's reply and one data
        // package in one write, and nothing more (as a lock-stepped one waits).
        let server = std::thread::spawn(move || {
            let (mut stream, _) = listener.accept().unwrap();
            let mut reader = PackageReader::default();
            let mut buffer = [0u8; 4096];
            let outputs = Recipe {
                id: 1,
                fields: vec![("timestamp".into(), FieldType::Double)],
            };
            loop {
                let n = stream.read(&mut buffer).unwrap();
                reader.push(&buffer[..n]);
                while let Some(package) = reader.next_package() {
                    let package = package.unwrap();
                    let reply = match package.kind {
                        PackageType::RequestProtocolVersion => vec![1],
                        PackageType::GetUrControlVersion => CONTROLLER_VERSION.encode(),
                        PackageType::SetupOutputs => outputs.reply(),
                        PackageType::Start => {
                            let mut both =
                                Package::new(PackageType::Start, vec![1]).encode().unwrap();
                            let data = outputs.pack(&[Value::Double(50.0)]).unwrap();
                            both.extend(data.encode().unwrap());
                            stream.write_all(&both).unwrap();
                            std::thread::sleep(Duration::from_secs(2));
                            return;
                        }
                        _ => continue,
                    };
                    let encoded = Package::new(package.kind, reply).encode().unwrap();
                    stream.write_all(&encoded).unwrap();
                }
            }
        });
        let second = Duration::from_secs(1);
        let client = RtdeClient::connect(address, 500.0, &["timestamp"], &[], second).unwrap();
        let sample = client.sample_after(f64::NEG_INFINITY, second).unwrap();
        assert_eq!((sample.time_s, sample.index), (50.0, 0));
        drop(client);
        server.join().unwrap();
    }

    #[test]
    fn a_session_streams_samples_in_controller_time_and_takes_inputs() {
        let (address, server) = controller();
        let second = Duration::from_secs(2);
        let inputs: &[&[&str]] = &[&["input_int_register_24", "input_double_register_24"]];
        let mut client =
            RtdeClient::connect(address, 500.0, &["timestamp", "actual_q"], inputs, second)
                .unwrap();
        assert_eq!(client.version.major, 5);
        let first = client.sample_after(0.0, second).unwrap();
        let later = client.sample_after(first.time_s + 0.1, second).unwrap();
        assert!(later.time_s > first.time_s + 0.1);
        assert_eq!(
            client.field(&later, "actual_q"),
            Some(Value::Vector6d([0.5; 6]))
        );
        client
            .send(0, &[Value::Int32(1), Value::Double(0.25)])
            .unwrap();
        assert!(
            client
                .send(0, &[Value::Double(1.0), Value::Double(0.25)])
                .is_err()
        );
        assert!(client.latest().unwrap().time_s >= later.time_s);
        drop(client);
        server.join().unwrap();
    }

    #[test]
    fn a_refused_field_and_a_lost_link_are_errors() {
        let (address, server) = controller();
        let refused = RtdeClient::connect(
            address,
            500.0,
            &["timestamp", "no_such_field"],
            &[],
            Duration::from_secs(2),
        );
        assert!(matches!(
            refused,
            Err(ClientError::Rtde(RtdeError::NotFound(ref name))) if name == "no_such_field"
        ));
        server.join().unwrap();
        // A controller that hangs up after the start: the reader says so to whoever waits.
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let address = listener.local_addr().unwrap();
        let hang_up = std::thread::spawn(move || {
            let (mut stream, _) = listener.accept().unwrap();
            let mut reader = PackageReader::default();
            let mut buffer = [0u8; 1024];
            let version = CONTROLLER_VERSION;
            loop {
                let n = stream.read(&mut buffer).unwrap();
                reader.push(&buffer[..n]);
                while let Some(Ok(p)) = reader.next_package() {
                    let reply = match p.kind {
                        PackageType::GetUrControlVersion => version.encode(),
                        PackageType::SetupOutputs => b"\x01DOUBLE".to_vec(),
                        _ => vec![1],
                    };
                    stream
                        .write_all(&Package::new(p.kind, reply).encode().unwrap())
                        .unwrap();
                    if p.kind == PackageType::Start {
                        return;
                    }
                }
            }
        });
        let client =
            RtdeClient::connect(address, 500.0, &["timestamp"], &[], Duration::from_secs(2))
                .unwrap();
        hang_up.join().unwrap();
        let lost = client.sample_after(0.0, Duration::from_secs(2));
        assert!(matches!(lost, Err(ClientError::Closed(_))), "{lost:?}");
    }
}

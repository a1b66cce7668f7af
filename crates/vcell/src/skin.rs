//! The virtual cell's skin: the simulated pads' readings published on the skin's topic over
//! TCPROS, one message per skin sample, each pad's value (NaN for a reading the simulator
//! lost), as the lab's skin controller publishes its pressures.

use std::io::Write;
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use blindgrasp_hardware::{PadReading, SkinReading};
use blindgrasp_real::skin::read_frame;
use blindgrasp_real::tcpros::{
    ANY_MD5, SKIN_DEFINITION, SKIN_MD5, SKIN_TOPIC, SKIN_TYPE, decode_header, encode_header,
    encode_pressures, frame,
};

const WRITE_TIMEOUT: Duration = Duration::from_millis(100);

/// The subscribers of the skin's topic.
#[derive(Clone, Default)]
pub struct SkinPublisher {
    subscribers: Arc<Mutex<Vec<TcpStream>>>,
    /// Samples sent to the newest subscriber (a lock-stepped host waits for them).
    sent_to_newest: Arc<AtomicU64>,
}

impl SkinPublisher {
    /// Takes subscribers from `listener` until the process ends: each that asks for the
    /// skin's topic in a type it may take is answered and sent every later sample.
    pub fn accept(&self, listener: TcpListener) {
        for stream in listener.incoming().flatten() {
            let Some((mut stream, reply, taken)) = handshake(stream) else {
                continue;
            };
            // Answered and listed under one lock: no sample falls between the two, so a
            // subscriber has every sample from its answer on.
            let mut subscribers = self.subscribers.lock().expect("the skin's lock");
            if stream.write_all(&reply).is_ok() && taken {
                subscribers.push(stream);
                self.sent_to_newest.store(0, Ordering::SeqCst);
            }
        }
    }

    /// `reading` to every subscriber; one that has gone is dropped.
    pub fn publish(&self, reading: &SkinReading) {
        let pressures: Vec<f32> = reading.pads.iter().map(PadReading::pressure).collect();
        let message = frame(&encode_pressures(&pressures));
        let mut subscribers = self.subscribers.lock().expect("the skin's lock");
        subscribers.retain_mut(|stream| stream.write_all(&message).is_ok());
        if !subscribers.is_empty() {
            self.sent_to_newest.fetch_add(1, Ordering::SeqCst);
        }
    }

    /// How many samples the newest subscriber has been sent.
    pub fn sent_to_newest(&self) -> u64 {
        self.sent_to_newest.load(Ordering::SeqCst)
    }
}

/// A subscriber's connection header read: the stream, the answer to it, and whether it is
/// taken (it asked for the skin).
fn handshake(mut stream: TcpStream) -> Option<(TcpStream, Vec<u8>, bool)> {
    stream.set_nodelay(true).ok()?;
    // A subscriber that stops reading is dropped, not waited for: the controller's clock
    // publishes.
    stream.set_write_timeout(Some(WRITE_TIMEOUT)).ok()?;
    let asked = decode_header(&read_frame(&mut stream).ok()?).ok()?;
    let topic = asked.get("topic").map(String::as_str);
    let md5 = asked.get("md5sum").map(String::as_str);
    let refusal = if topic != Some(SKIN_TOPIC) {
        Some(format!("no topic {topic:?} here, only {SKIN_TOPIC}"))
    } else if !matches!(md5, Some(ANY_MD5 | SKIN_MD5)) {
        Some(format!("md5sum {md5:?} is not {SKIN_TYPE}'s {SKIN_MD5}"))
    } else {
        None
    };
    let reply = match &refusal {
        Some(error) => encode_header(&[("error", error)]),
        None => encode_header(&[
            ("callerid", "/blindgrasp_vcell"),
            ("topic", SKIN_TOPIC),
            ("type", SKIN_TYPE),
            ("md5sum", SKIN_MD5),
            ("message_definition", SKIN_DEFINITION),
            ("latching", "0"),
        ]),
    };
    Some((stream, reply, refusal.is_none()))
}

//! The virtual cell's skin: the simulated pads' readings published on the skin's topic over
//! TCPROS, one message per skin sample, each pad's value (NaN for a reading the simulator
//! lost), as the lab's skin controller publishes its pressures.

use std::io::Write;
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use blindgrasp_hardware::SkinReading;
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
}

impl SkinPublisher {
    /// Takes subscribers from `listener` until the process ends: each that asks for the
    /// skin's topic in a type it may take is answered and sent every later sample.
    pub fn accept(&self, listener: TcpListener) {
        for stream in listener.incoming().flatten() {
            if let Some(stream) = handshake(stream) {
                self.subscribers
                    .lock()
                    .expect("the skin's lock")
                    .push(stream);
            }
        }
    }

    /// `reading` to every subscriber; one that has gone is dropped.
    pub fn publish(&self, reading: &SkinReading) {
        let pressures: Vec<f32> = reading
            .pads
            .iter()
            .map(|pad| pad.value.map_or(f32::NAN, |v| v as f32))
            .collect();
        let message = frame(&encode_pressures(&pressures));
        self.subscribers
            .lock()
            .expect("the skin's lock")
            .retain_mut(|stream| stream.write_all(&message).is_ok());
    }
}

/// A subscriber's connection header answered: the stream, when it asked for the skin.
fn handshake(mut stream: TcpStream) -> Option<TcpStream> {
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
    stream.write_all(&reply).ok()?;
    refusal.is_none().then_some(stream)
}

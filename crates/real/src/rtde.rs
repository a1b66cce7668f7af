//! RTDE, the UR controller's real-time data exchange (port 30004), as a codec: packages framed
//! and read back, recipes set up and their data packed and unpacked. No I/O: a client or a
//! server feeds it bytes and writes what it returns.
//!
//! Every package is a 3-byte header — `uint16` size (big-endian, the header included), `uint8`
//! type — then its payload, every number big-endian (UR's `rtde/rtde.py` and
//! `rtde/serialize.py`; `docs/real-cell.md`, "RTDE").

/// The protocol version clients ask for (UR's Python client, urcl and ur_rtde all send 2).
pub const PROTOCOL_VERSION: u16 = 2;

const HEADER_BYTES: usize = 3;

/// What a package is, by its type byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PackageType {
    RequestProtocolVersion,
    GetUrControlVersion,
    TextMessage,
    DataPackage,
    SetupOutputs,
    SetupInputs,
    Start,
    Pause,
}

impl PackageType {
    const ALL: [PackageType; 8] = [
        PackageType::RequestProtocolVersion,
        PackageType::GetUrControlVersion,
        PackageType::TextMessage,
        PackageType::DataPackage,
        PackageType::SetupOutputs,
        PackageType::SetupInputs,
        PackageType::Start,
        PackageType::Pause,
    ];

    pub fn byte(self) -> u8 {
        match self {
            PackageType::RequestProtocolVersion => b'V',
            PackageType::GetUrControlVersion => b'v',
            PackageType::TextMessage => b'M',
            PackageType::DataPackage => b'U',
            PackageType::SetupOutputs => b'O',
            PackageType::SetupInputs => b'I',
            PackageType::Start => b'S',
            PackageType::Pause => b'P',
        }
    }

    pub fn from_byte(byte: u8) -> Option<PackageType> {
        PackageType::ALL.into_iter().find(|t| t.byte() == byte)
    }
}

/// A package that does not read as RTDE, or a recipe the controller refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RtdeError {
    #[error("an RTDE package of {0} bytes is longer than its 16-bit size can say")]
    TooLong(usize),
    #[error("an RTDE header gives size {0}, less than the header itself")]
    BadSize(u16),
    #[error("unknown RTDE package type 0x{0:02x}")]
    UnknownType(u8),
    #[error("an RTDE {kind:?} payload of {got} bytes, {expected} expected")]
    PayloadLength {
        kind: PackageType,
        expected: usize,
        got: usize,
    },
    #[error("an RTDE recipe's text is not UTF-8")]
    NotText,
    #[error("the controller does not know the RTDE field `{0}`")]
    NotFound(String),
    #[error("the RTDE input `{0}` is in use (by a fieldbus or another client)")]
    InUse(String),
    #[error("the controller answered a recipe of {names} names with {types} types")]
    RecipeMismatch { names: usize, types: usize },
    #[error("unknown RTDE field type `{0}`")]
    UnknownFieldType(String),
    #[error("the controller refused the recipe (id 0)")]
    RecipeRefused,
    #[error("RTDE field `{name}` is a {expected}, given a {given}")]
    WrongValue {
        name: String,
        expected: &'static str,
        given: &'static str,
    },
}

/// One whole package.
#[derive(Debug, Clone, PartialEq)]
pub struct Package {
    pub kind: PackageType,
    pub payload: Vec<u8>,
}

impl Package {
    pub fn new(kind: PackageType, payload: Vec<u8>) -> Package {
        Package { kind, payload }
    }

    /// The package as it goes on the wire.
    pub fn encode(&self) -> Result<Vec<u8>, RtdeError> {
        let size = HEADER_BYTES + self.payload.len();
        let size_field = u16::try_from(size).map_err(|_| RtdeError::TooLong(size))?;
        let mut bytes = Vec::with_capacity(size);
        bytes.extend_from_slice(&size_field.to_be_bytes());
        bytes.push(self.kind.byte());
        bytes.extend_from_slice(&self.payload);
        Ok(bytes)
    }
}

/// Packages out of a byte stream that arrives in pieces of any size.
#[derive(Debug, Default)]
pub struct PackageReader {
    pending: Vec<u8>,
}

impl PackageReader {
    pub fn push(&mut self, bytes: &[u8]) {
        self.pending.extend_from_slice(bytes);
    }

    /// The next whole package, if one has arrived.
    pub fn next_package(&mut self) -> Option<Result<Package, RtdeError>> {
        if self.pending.len() < HEADER_BYTES {
            return None;
        }
        let size = u16::from_be_bytes([self.pending[0], self.pending[1]]);
        if usize::from(size) < HEADER_BYTES {
            return Some(Err(RtdeError::BadSize(size)));
        }
        if self.pending.len() < usize::from(size) {
            return None;
        }
        let whole: Vec<u8> = self.pending.drain(..usize::from(size)).collect();
        Some(match PackageType::from_byte(whole[2]) {
            Some(kind) => Ok(Package::new(kind, whole[HEADER_BYTES..].to_vec())),
            None => Err(RtdeError::UnknownType(whole[2])),
        })
    }
}

/// The controller's software version (`GET_URCONTROL_VERSION`'s reply).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerVersion {
    pub major: u32,
    pub minor: u32,
    pub bugfix: u32,
    pub build: u32,
}

impl ControllerVersion {
    /// The fastest output rate the controller serves: 500 Hz on e-Series (major 5 and up),
    /// 125 Hz on CB3 (urcl `rtde_client.cpp`; ur_rtde's default the same).
    pub fn max_frequency_hz(&self) -> f64 {
        if self.major > 3 { 500.0 } else { 125.0 }
    }

    pub fn encode(&self) -> Vec<u8> {
        [self.major, self.minor, self.bugfix, self.build]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect()
    }

    pub fn decode(payload: &[u8]) -> Result<ControllerVersion, RtdeError> {
        let words = exactly::<16>(PackageType::GetUrControlVersion, payload)?;
        let word = |i: usize| u32::from_be_bytes(words[4 * i..4 * i + 4].try_into().unwrap());
        Ok(ControllerVersion {
            major: word(0),
            minor: word(1),
            bugfix: word(2),
            build: word(3),
        })
    }
}

fn exactly<const N: usize>(kind: PackageType, payload: &[u8]) -> Result<[u8; N], RtdeError> {
    payload.try_into().map_err(|_| RtdeError::PayloadLength {
        kind,
        expected: N,
        got: payload.len(),
    })
}

/// The client's requests, as packages.
pub mod request {
    use super::{Package, PackageType};

    pub fn protocol_version(version: u16) -> Package {
        Package::new(
            PackageType::RequestProtocolVersion,
            version.to_be_bytes().to_vec(),
        )
    }

    pub fn controller_version() -> Package {
        Package::new(PackageType::GetUrControlVersion, Vec::new())
    }

    /// Protocol 2: the rate, then the names, comma-separated.
    pub fn setup_outputs(frequency_hz: f64, names: &[&str]) -> Package {
        let mut payload = frequency_hz.to_be_bytes().to_vec();
        payload.extend_from_slice(names.join(",").as_bytes());
        Package::new(PackageType::SetupOutputs, payload)
    }

    pub fn setup_inputs(names: &[&str]) -> Package {
        Package::new(PackageType::SetupInputs, names.join(",").into_bytes())
    }

    pub fn start() -> Package {
        Package::new(PackageType::Start, Vec::new())
    }

    pub fn pause() -> Package {
        Package::new(PackageType::Pause, Vec::new())
    }
}

/// A one-byte yes or no (`REQUEST_PROTOCOL_VERSION`, `START` and `PAUSE` replies).
pub fn accepted(kind: PackageType, payload: &[u8]) -> Result<bool, RtdeError> {
    Ok(exactly::<1>(kind, payload)?[0] != 0)
}

/// The names of a setup request, as a server reads them: clients may end them with a comma
/// (ur_rtde sends `"a,b,"`), which names nothing.
pub fn setup_names(text: &[u8]) -> Result<Vec<String>, RtdeError> {
    let text = std::str::from_utf8(text).map_err(|_| RtdeError::NotText)?;
    Ok(text
        .split(',')
        .filter(|name| !name.is_empty())
        .map(str::to_string)
        .collect())
}

/// The type of a recipe's field, by its RTDE name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldType {
    Bool,
    Uint8,
    Uint32,
    Uint64,
    Int32,
    Double,
    Vector3d,
    Vector6d,
    Vector6Int32,
    Vector6Uint32,
}

impl FieldType {
    const ALL: [FieldType; 10] = [
        FieldType::Bool,
        FieldType::Uint8,
        FieldType::Uint32,
        FieldType::Uint64,
        FieldType::Int32,
        FieldType::Double,
        FieldType::Vector3d,
        FieldType::Vector6d,
        FieldType::Vector6Int32,
        FieldType::Vector6Uint32,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FieldType::Bool => "BOOL",
            FieldType::Uint8 => "UINT8",
            FieldType::Uint32 => "UINT32",
            FieldType::Uint64 => "UINT64",
            FieldType::Int32 => "INT32",
            FieldType::Double => "DOUBLE",
            FieldType::Vector3d => "VECTOR3D",
            FieldType::Vector6d => "VECTOR6D",
            FieldType::Vector6Int32 => "VECTOR6INT32",
            FieldType::Vector6Uint32 => "VECTOR6UINT32",
        }
    }

    pub fn from_name(name: &str) -> Option<FieldType> {
        FieldType::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Bytes of one value on the wire.
    pub fn size(self) -> usize {
        match self {
            FieldType::Bool | FieldType::Uint8 => 1,
            FieldType::Uint32 | FieldType::Int32 => 4,
            FieldType::Uint64 | FieldType::Double => 8,
            FieldType::Vector3d => 24,
            FieldType::Vector6d => 48,
            FieldType::Vector6Int32 | FieldType::Vector6Uint32 => 24,
        }
    }
}

/// One field's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Bool(bool),
    Uint8(u8),
    Uint32(u32),
    Uint64(u64),
    Int32(i32),
    Double(f64),
    Vector3d([f64; 3]),
    Vector6d([f64; 6]),
    Vector6Int32([i32; 6]),
    Vector6Uint32([u32; 6]),
}

impl Value {
    /// Zero of `kind`: a field nothing drives.
    pub fn zero(kind: FieldType) -> Value {
        match kind {
            FieldType::Bool => Value::Bool(false),
            FieldType::Uint8 => Value::Uint8(0),
            FieldType::Uint32 => Value::Uint32(0),
            FieldType::Uint64 => Value::Uint64(0),
            FieldType::Int32 => Value::Int32(0),
            FieldType::Double => Value::Double(0.0),
            FieldType::Vector3d => Value::Vector3d([0.0; 3]),
            FieldType::Vector6d => Value::Vector6d([0.0; 6]),
            FieldType::Vector6Int32 => Value::Vector6Int32([0; 6]),
            FieldType::Vector6Uint32 => Value::Vector6Uint32([0; 6]),
        }
    }

    pub fn field_type(&self) -> FieldType {
        match self {
            Value::Bool(_) => FieldType::Bool,
            Value::Uint8(_) => FieldType::Uint8,
            Value::Uint32(_) => FieldType::Uint32,
            Value::Uint64(_) => FieldType::Uint64,
            Value::Int32(_) => FieldType::Int32,
            Value::Double(_) => FieldType::Double,
            Value::Vector3d(_) => FieldType::Vector3d,
            Value::Vector6d(_) => FieldType::Vector6d,
            Value::Vector6Int32(_) => FieldType::Vector6Int32,
            Value::Vector6Uint32(_) => FieldType::Vector6Uint32,
        }
    }

    fn write(&self, out: &mut Vec<u8>) {
        match *self {
            Value::Bool(v) => out.push(v as u8),
            Value::Uint8(v) => out.push(v),
            Value::Uint32(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Uint64(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Int32(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Double(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Vector3d(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Vector6d(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Vector6Int32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Vector6Uint32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
        }
    }

    /// A value of `kind` from exactly `kind.size()` bytes.
    fn read(kind: FieldType, bytes: &[u8]) -> Value {
        let f64_at = |i: usize| f64::from_be_bytes(bytes[8 * i..8 * i + 8].try_into().unwrap());
        let u32_at = |i: usize| u32::from_be_bytes(bytes[4 * i..4 * i + 4].try_into().unwrap());
        match kind {
            FieldType::Bool => Value::Bool(bytes[0] != 0),
            FieldType::Uint8 => Value::Uint8(bytes[0]),
            FieldType::Uint32 => Value::Uint32(u32_at(0)),
            FieldType::Uint64 => Value::Uint64(u64::from_be_bytes(bytes.try_into().unwrap())),
            FieldType::Int32 => Value::Int32(u32_at(0) as i32),
            FieldType::Double => Value::Double(f64_at(0)),
            FieldType::Vector3d => Value::Vector3d(std::array::from_fn(f64_at)),
            FieldType::Vector6d => Value::Vector6d(std::array::from_fn(f64_at)),
            FieldType::Vector6Int32 => {
                Value::Vector6Int32(std::array::from_fn(|i| u32_at(i) as i32))
            }
            FieldType::Vector6Uint32 => Value::Vector6Uint32(std::array::from_fn(u32_at)),
        }
    }
}

/// A recipe the controller set up: its id, and each field's name and type, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Recipe {
    pub id: u8,
    pub fields: Vec<(String, FieldType)>,
}

impl Recipe {
    /// A sample's value of the field `name`, if the recipe has it.
    pub fn value(&self, sample: &crate::rtde_client::Sample, name: &str) -> Option<Value> {
        let at = self.fields.iter().position(|(n, _)| n == name)?;
        sample.values.get(at).copied()
    }

    /// From the controller's reply to a setup of `names`: the id, then one type per name.
    /// An unknown name (`NOT_FOUND`), a taken input (`IN_USE`) or id 0 is refused, naming it.
    pub fn from_reply(names: &[&str], payload: &[u8]) -> Result<Recipe, RtdeError> {
        let (&id, types) = payload.split_first().ok_or(RtdeError::RecipeRefused)?;
        let types = std::str::from_utf8(types).map_err(|_| RtdeError::NotText)?;
        let types: Vec<&str> = types.split(',').collect();
        if types.len() != names.len() {
            return Err(RtdeError::RecipeMismatch {
                names: names.len(),
                types: types.len(),
            });
        }
        let fields = names
            .iter()
            .zip(&types)
            .map(|(&name, &kind)| match kind {
                "NOT_FOUND" => Err(RtdeError::NotFound(name.to_string())),
                "IN_USE" => Err(RtdeError::InUse(name.to_string())),
                other => FieldType::from_name(other)
                    .map(|t| (name.to_string(), t))
                    .ok_or_else(|| RtdeError::UnknownFieldType(other.to_string())),
            })
            .collect::<Result<Vec<_>, _>>()?;
        if id == 0 {
            return Err(RtdeError::RecipeRefused);
        }
        Ok(Recipe { id, fields })
    }

    /// The reply a controller gives to this recipe's setup: the id, then the types.
    pub fn reply(&self) -> Vec<u8> {
        let types: Vec<&str> = self.fields.iter().map(|(_, t)| t.name()).collect();
        let mut payload = vec![self.id];
        payload.extend_from_slice(types.join(",").as_bytes());
        payload
    }

    /// A data package of this recipe: the id, then `values` in the recipe's order.
    pub fn pack(&self, values: &[Value]) -> Result<Package, RtdeError> {
        if values.len() != self.fields.len() {
            return Err(RtdeError::RecipeMismatch {
                names: self.fields.len(),
                types: values.len(),
            });
        }
        let mut payload = vec![self.id];
        for ((name, kind), value) in self.fields.iter().zip(values) {
            if value.field_type() != *kind {
                return Err(RtdeError::WrongValue {
                    name: name.clone(),
                    expected: kind.name(),
                    given: value.field_type().name(),
                });
            }
            value.write(&mut payload);
        }
        Ok(Package::new(PackageType::DataPackage, payload))
    }

    /// The values of a data package's payload of this recipe.
    pub fn unpack(&self, payload: &[u8]) -> Result<Vec<Value>, RtdeError> {
        let expected = 1 + self.fields.iter().map(|(_, t)| t.size()).sum::<usize>();
        if payload.len() != expected || payload[0] != self.id {
            return Err(RtdeError::PayloadLength {
                kind: PackageType::DataPackage,
                expected,
                got: payload.len(),
            });
        }
        let mut at = 1;
        Ok(self
            .fields
            .iter()
            .map(|(_, kind)| {
                let value = Value::read(*kind, &payload[at..at + kind.size()]);
                at += kind.size();
                value
            })
            .collect())
    }
}

/// A text message of protocol 2: the message, its source, its level (0 exception, 1 error,
/// 2 warning, 3 info).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextMessage {
    pub message: String,
    pub source: String,
    pub level: u8,
}

impl TextMessage {
    pub fn encode(&self) -> Vec<u8> {
        let mut payload = Vec::new();
        for text in [&self.message, &self.source] {
            let bytes = &text.as_bytes()[..text.len().min(255)];
            payload.push(bytes.len() as u8);
            payload.extend_from_slice(bytes);
        }
        payload.push(self.level);
        payload
    }

    pub fn decode(payload: &[u8]) -> Result<TextMessage, RtdeError> {
        let short = || RtdeError::PayloadLength {
            kind: PackageType::TextMessage,
            expected: 3,
            got: payload.len(),
        };
        let mut at = 0;
        let mut text = || -> Result<String, RtdeError> {
            let len = usize::from(*payload.get(at).ok_or_else(short)?);
            let bytes = payload.get(at + 1..at + 1 + len).ok_or_else(short)?;
            at += 1 + len;
            String::from_utf8(bytes.to_vec()).map_err(|_| RtdeError::NotText)
        };
        let message = text()?;
        let source = text()?;
        let level = *payload.get(at).ok_or_else(short)?;
        Ok(TextMessage {
            message,
            source,
            level,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(hex: &str) -> Vec<u8> {
        hex.split_whitespace()
            .map(|b| u8::from_str_radix(b, 16).unwrap())
            .collect()
    }

    // The byte dumps of docs/real-cell.md ("RTDE", "Concrete bytes"): Python's
    // `struct.pack(">HB", …)` framing as UR's `rtde/rtde.py` writes it.
    #[test]
    fn requests_and_replies_are_the_bytes_ur_clients_send_and_read() {
        let wire = |p: Package| p.encode().unwrap();
        assert_eq!(wire(request::protocol_version(2)), bytes("00 05 56 00 02"));
        assert_eq!(wire(request::controller_version()), bytes("00 03 76"));
        assert_eq!(
            wire(request::setup_outputs(500.0, &["timestamp", "actual_q"])),
            bytes(
                "00 1d 4f 40 7f 40 00 00 00 00 00 74 69 6d 65 73 74 61 6d 70 2c 61 63 74 75 61 6c 5f 71"
            )
        );
        assert_eq!(wire(request::start()), bytes("00 03 53"));
        let version = ControllerVersion {
            major: 5,
            minor: 15,
            bugfix: 0,
            build: 0,
        };
        let reply = wire(Package::new(
            PackageType::GetUrControlVersion,
            version.encode(),
        ));
        assert_eq!(
            reply,
            bytes("00 13 76 00 00 00 05 00 00 00 0f 00 00 00 00 00 00 00 00")
        );
        assert_eq!(ControllerVersion::decode(&reply[3..]), Ok(version));
        assert_eq!(version.max_frequency_hz(), 500.0);
        assert!(accepted(PackageType::RequestProtocolVersion, &bytes("01")).unwrap());
        assert!(accepted(PackageType::Start, &bytes("01 00")).is_err());
        let message = TextMessage {
            message: "hello".into(),
            source: "src".into(),
            level: 3,
        };
        let wired = wire(Package::new(PackageType::TextMessage, message.encode()));
        assert_eq!(wired, bytes("00 0e 4d 05 68 65 6c 6c 6f 03 73 72 63 03"));
        assert_eq!(TextMessage::decode(&wired[3..]), Ok(message));
    }

    #[test]
    fn a_recipe_packs_and_unpacks_its_fields_in_order() {
        let reply = bytes("01 44 4f 55 42 4c 45 2c 56 45 43 54 4f 52 36 44");
        let outputs = Recipe::from_reply(&["timestamp", "actual_q"], &reply).unwrap();
        assert_eq!(outputs.reply(), reply);
        let q = [0.0, -1.57, 1.57, -1.57, -1.57, 0.25];
        let values = [Value::Double(12.5), Value::Vector6d(q)];
        let package = outputs.pack(&values).unwrap();
        let wired = package.encode().unwrap();
        // 3 + 1 + 8 + 48 bytes; the payload as UR's `rtde/serialize.py` packs the same values
        // (`DataConfig.pack`, RTDE_Python_Client_Library 647788c).
        assert_eq!(wired.len(), 60);
        assert_eq!(&wired[..3], &bytes("00 3c 55")[..]);
        assert_eq!(
            package.payload,
            bytes(
                "01 40 29 00 00 00 00 00 00 00 00 00 00 00 00 00 00 bf f9 1e b8 51 eb 85 1f \
                 3f f9 1e b8 51 eb 85 1f bf f9 1e b8 51 eb 85 1f bf f9 1e b8 51 eb 85 1f \
                 3f d0 00 00 00 00 00 00"
            )
        );
        assert_eq!(outputs.unpack(&package.payload).unwrap(), values);
        let inputs = Recipe {
            id: 1,
            fields: vec![
                ("input_int_register_24".into(), FieldType::Int32),
                ("input_double_register_24".into(), FieldType::Double),
            ],
        };
        let input = inputs
            .pack(&[Value::Int32(3), Value::Double(0.25)])
            .unwrap();
        assert_eq!(
            input.encode().unwrap(),
            bytes("00 10 55 01 00 00 00 03 3f d0 00 00 00 00 00 00")
        );
        let wrong = inputs.pack(&[Value::Double(3.0), Value::Double(0.25)]);
        assert!(matches!(wrong, Err(RtdeError::WrongValue { .. })));
        assert!(outputs.unpack(&input.payload).is_err());
    }

    #[test]
    fn a_refused_recipe_names_the_field() {
        let names = ["timestamp", "actual_qq", "input_int_register_0"];
        let unknown = Recipe::from_reply(&names, b"\x01DOUBLE,NOT_FOUND,INT32");
        assert_eq!(unknown, Err(RtdeError::NotFound("actual_qq".into())));
        let taken = Recipe::from_reply(&names, b"\x01DOUBLE,VECTOR6D,IN_USE");
        assert_eq!(taken, Err(RtdeError::InUse("input_int_register_0".into())));
        let refused = Recipe::from_reply(&names, b"\x00DOUBLE,VECTOR6D,INT32");
        assert_eq!(refused, Err(RtdeError::RecipeRefused));
        let short = Recipe::from_reply(&names, b"\x01DOUBLE");
        assert!(matches!(short, Err(RtdeError::RecipeMismatch { .. })));
        // ur_rtde ends its names with a comma.
        assert_eq!(
            setup_names(b"timestamp,actual_q,").unwrap(),
            ["timestamp", "actual_q"]
        );
    }

    #[test]
    fn packages_are_read_back_from_a_stream_cut_anywhere() {
        let packages = [
            request::protocol_version(PROTOCOL_VERSION),
            request::setup_inputs(&["input_int_register_24"]),
            request::start(),
            Package::new(PackageType::DataPackage, vec![1; 57]),
        ];
        let stream: Vec<u8> = packages.iter().flat_map(|p| p.encode().unwrap()).collect();
        for piece in [1, 2, 3, 7, stream.len()] {
            let mut reader = PackageReader::default();
            let mut read = Vec::new();
            for chunk in stream.chunks(piece) {
                reader.push(chunk);
                while let Some(package) = reader.next_package() {
                    read.push(package.unwrap());
                }
            }
            assert_eq!(read, packages, "pieces of {piece} bytes");
        }
        let mut garbage = PackageReader::default();
        garbage.push(&bytes("00 02 56"));
        assert_eq!(garbage.next_package(), Some(Err(RtdeError::BadSize(2))));
        let mut unknown = PackageReader::default();
        unknown.push(&bytes("00 03 58"));
        assert_eq!(
            unknown.next_package(),
            Some(Err(RtdeError::UnknownType(0x58)))
        );
        let long = Package::new(PackageType::DataPackage, vec![0; 70_000]);
        assert_eq!(long.encode(), Err(RtdeError::TooLong(70_003)));
    }
}

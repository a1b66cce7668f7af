//! A ROS 1 node's side of the master, for one topic: a publisher registers its TCPROS port
//! and answers subscribers' `requestTopic`; a subscriber asks the master for the topic's
//! publishers and one of them for its TCPROS port. Each node serves its slave API (XML-RPC)
//! on a port of its own. Sources: the ROS wiki's "ROS/Master API", "ROS/Slave API" and
//! "ROS/Technical Overview".

use std::net::{SocketAddr, TcpListener, ToSocketAddrs};
use std::time::Duration;

use crate::xmlrpc::{self, Xml, XmlRpcError};

/// The longest one call to the master or a node may take.
const CALL_TIMEOUT: Duration = Duration::from_secs(5);

/// A master or node that did not answer as the API says.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Ros1Error {
    #[error(transparent)]
    XmlRpc(#[from] XmlRpcError),
    #[error("{api} {method}: {reply:?}")]
    Refused {
        api: String,
        method: &'static str,
        reply: Xml,
    },
    #[error("no publisher of {0} is registered with the master")]
    NoPublisher(String),
    #[error("the node's slave API: {0}")]
    Io(String),
}

/// Calls `method` and takes the value of its `[code, status, value]` reply, code 1.
fn api_call(api: &str, method: &'static str, params: &[Xml]) -> Result<Xml, Ros1Error> {
    let reply = xmlrpc::call(api, method, params, CALL_TIMEOUT)?;
    match reply.as_array() {
        Some([code, _, value]) if code.as_int() == Some(1) => Ok(value.clone()),
        _ => Err(Ros1Error::Refused {
            api: api.to_owned(),
            method,
            reply,
        }),
    }
}

/// Serves a node's slave API on `host` with `answer` for what it publishes (`requestTopic`),
/// and the API's other calls acknowledged; its URI.
fn slave_api(
    host: &str,
    answer: impl Fn(&str, &[Xml]) -> Option<Xml> + Send + 'static,
) -> Result<String, Ros1Error> {
    let listener = TcpListener::bind((host, 0)).map_err(|e| Ros1Error::Io(e.to_string()))?;
    let address = listener
        .local_addr()
        .map_err(|e| Ros1Error::Io(e.to_string()))?;
    std::thread::spawn(move || {
        xmlrpc::serve(listener, |method, params| {
            answer(method, params).unwrap_or_else(|| match method {
                "getPid" => ok(Xml::Int(std::process::id() as i32)),
                _ => ok(Xml::Int(0)),
            })
        })
    });
    Ok(format!("http://{address}/"))
}

/// This machine's address on the way to `master`'s host: where the master can call back.
fn host_toward(master: &str) -> Result<String, Ros1Error> {
    let authority = master
        .strip_prefix("http://")
        .and_then(|rest| rest.split('/').next())
        .ok_or_else(|| Ros1Error::Io(format!("{master}: not an http:// URI")))?;
    let io = |e: std::io::Error| Ros1Error::Io(format!("{master}: {e}"));
    let socket = std::net::UdpSocket::bind("0.0.0.0:0").map_err(io)?;
    // A UDP connect sends nothing: it only picks the route, and so the local address.
    socket.connect(authority).map_err(io)?;
    Ok(socket.local_addr().map_err(io)?.ip().to_string())
}

fn ok(value: Xml) -> Xml {
    Xml::Array(vec![Xml::Int(1), Xml::str(""), value])
}

/// Registers `node` with the master at `master` as the publisher of `topic` (`kind`), its
/// messages served on `tcpros`; the node's slave API runs until the process ends.
pub fn advertise(
    master: &str,
    node: &str,
    topic: &str,
    kind: &str,
    tcpros: SocketAddr,
) -> Result<(), Ros1Error> {
    let published = topic.to_owned();
    let api = slave_api(&tcpros.ip().to_string(), move |method, params| {
        let asked = params.get(1).and_then(Xml::as_str);
        (method == "requestTopic").then(|| {
            if asked != Some(published.as_str()) {
                return Xml::Array(vec![
                    Xml::Int(-1),
                    Xml::Str(format!("not a publisher of {asked:?}")),
                    Xml::Int(0),
                ]);
            }
            ok(Xml::Array(vec![
                Xml::str("TCPROS"),
                Xml::Str(tcpros.ip().to_string()),
                Xml::Int(i32::from(tcpros.port())),
            ]))
        })
    })?;
    let params = [
        Xml::str(node),
        Xml::str(topic),
        Xml::str(kind),
        Xml::Str(api),
    ];
    api_call(master, "registerPublisher", &params)?;
    Ok(())
}

/// The TCPROS address of a publisher of `topic`, found through the master at `master`, for
/// `node` (whose slave API, on the address this machine reaches the master from,
/// acknowledges the master's updates).
pub fn find_publisher(master: &str, node: &str, topic: &str) -> Result<SocketAddr, Ros1Error> {
    let api = slave_api(&host_toward(master)?, |_, _| None)?;
    let params = [
        Xml::str(node),
        Xml::str(topic),
        Xml::str("*"),
        Xml::Str(api),
    ];
    let publishers = api_call(master, "registerSubscriber", &params)?;
    let first = publishers
        .as_array()
        .and_then(|p| p.first())
        .and_then(Xml::as_str)
        .ok_or_else(|| Ros1Error::NoPublisher(topic.to_owned()))?;
    let protocols = Xml::Array(vec![Xml::Array(vec![Xml::str("TCPROS")])]);
    let reply = api_call(
        first,
        "requestTopic",
        &[Xml::str(node), Xml::str(topic), protocols],
    )?;
    let refused = || Ros1Error::Refused {
        api: first.to_owned(),
        method: "requestTopic",
        reply: reply.clone(),
    };
    let Some([protocol, host, port]) = reply.as_array() else {
        return Err(refused());
    };
    let (Some("TCPROS"), Some(host), Some(port)) =
        (protocol.as_str(), host.as_str(), port.as_int())
    else {
        return Err(refused());
    };
    let port = u16::try_from(port).map_err(|_| refused())?;
    (host, port)
        .to_socket_addrs()
        .map_err(|e| Ros1Error::Io(format!("{host}:{port}: {e}")))?
        .next()
        .ok_or_else(refused)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A master that keeps each topic's publishers, as the Master API says: enough for one
    /// publisher and one subscriber to meet (rosmaster itself is in `scripts/ros1_check.py`).
    fn master() -> String {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let uri = format!("http://{}/", listener.local_addr().unwrap());
        let publishers: Arc<Mutex<Vec<(String, String)>>> = Arc::default();
        std::thread::spawn(move || {
            xmlrpc::serve(listener, |method, params| {
                let text = |i: usize| params[i].as_str().unwrap().to_owned();
                let mut known = publishers.lock().unwrap();
                match method {
                    "registerPublisher" => {
                        known.push((text(1), text(3)));
                        ok(Xml::Array(vec![]))
                    }
                    "registerSubscriber" => ok(Xml::Array(
                        known
                            .iter()
                            .filter(|(topic, _)| *topic == text(1))
                            .map(|(_, api)| Xml::Str(api.clone()))
                            .collect(),
                    )),
                    _ => Xml::Array(vec![Xml::Int(-1), Xml::str("unknown"), Xml::Int(0)]),
                }
            })
        });
        uri
    }

    #[test]
    fn a_subscriber_finds_a_publisher_s_tcpros_port_through_the_master() {
        let master = master();
        let tcpros: SocketAddr = "127.0.0.1:4321".parse().unwrap();
        advertise(&master, "/cell", "/skin", "airskin/AirskinStatus", tcpros).unwrap();
        assert_eq!(find_publisher(&master, "/host", "/skin",), Ok(tcpros));
        assert_eq!(
            find_publisher(&master, "/host", "/nothing"),
            Err(Ros1Error::NoPublisher("/nothing".into()))
        );
    }
}

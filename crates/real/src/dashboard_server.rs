//! The controller's side of the dashboard (port 29999), for a virtual cell: a greeting line,
//! then one reply line for every command line, from a `DashboardState` the commands change
//! as a controller's do.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;

use crate::dashboard::{
    Command, DashboardState, ProgramState, RobotMode, SafetyStatus, reply_line,
};

/// The line a dashboard server greets a client with (ur_rtde reads one line on connect).
pub const GREETING: &str = "Connected: Universal Robots Dashboard Server\n";

/// What answers a dashboard's commands: a controller's state, which they change.
pub trait Controller {
    /// The reply line to `command`, the command carried out.
    fn answer(&mut self, command: &Command) -> String;
}

impl Controller for DashboardState {
    fn answer(&mut self, command: &Command) -> String {
        let reply = reply_line(command, self);
        act(command, self);
        reply
    }
}

/// Serves one client until it disconnects; `controller` answers the commands.
pub fn serve(stream: TcpStream, controller: &mut dyn Controller) -> std::io::Result<()> {
    let mut writer = stream.try_clone()?;
    writer.write_all(GREETING.as_bytes())?;
    for line in BufReader::new(stream).lines() {
        let line = line?;
        let reply = match Command::from_line(&line) {
            Some(command) => controller.answer(&command),
            None => format!("Could not understand: '{line}'\n"),
        };
        writer.write_all(reply.as_bytes())?;
    }
    Ok(())
}

/// What a command changes in the controller.
fn act(command: &Command, state: &mut DashboardState) {
    match command {
        Command::UnlockProtectiveStop if state.safety_status == SafetyStatus::ProtectiveStop => {
            state.safety_status = SafetyStatus::Normal;
        }
        Command::PowerOn => state.robot_mode = RobotMode::Idle,
        Command::BrakeRelease => state.robot_mode = RobotMode::Running,
        Command::Play => state.program = ProgramState::Playing,
        Command::Stop => state.program = ProgramState::Stopped,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    #[test]
    fn an_unlock_ends_the_protective_stop_and_play_and_stop_the_program() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let address = listener.local_addr().unwrap();
        let server = std::thread::spawn(move || {
            let mut state = DashboardState {
                polyscope_version: "5.15.0.0".into(),
                robot_mode: RobotMode::Running,
                safety_status: SafetyStatus::ProtectiveStop,
                program: ProgramState::Stopped,
                program_name: "blindgrasp".into(),
                remote_control: true,
            };
            let (stream, _) = listener.accept().unwrap();
            serve(stream, &mut state).unwrap();
            state
        });
        let stream = TcpStream::connect(address).unwrap();
        let mut writer = stream.try_clone().unwrap();
        let mut lines = BufReader::new(stream).lines();
        assert_eq!(format!("{}\n", lines.next().unwrap().unwrap()), GREETING);
        let mut ask = |line: &str| {
            writer.write_all(line.as_bytes()).unwrap();
            lines.next().unwrap().unwrap()
        };
        assert_eq!(ask("safetystatus\n"), "Safetystatus: PROTECTIVE_STOP");
        assert_eq!(ask("unlock protective stop\n"), "Protective stop releasing");
        assert_eq!(ask("safetystatus\n"), "Safetystatus: NORMAL");
        assert_eq!(ask("play\n"), "Starting program");
        assert_eq!(ask("running\n"), "Program running: true");
        assert_eq!(ask("stop\n"), "Stopped");
        assert_eq!(ask("fly\n"), "Could not understand: 'fly'");
        drop(writer);
        drop(lines);
        let state = server.join().unwrap();
        assert_eq!(state.program, ProgramState::Stopped);
    }
}

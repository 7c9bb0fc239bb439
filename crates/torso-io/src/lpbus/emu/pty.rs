//! A raw pseudo-terminal pair for the emulator (rustix `openpt`, `grantpt`, `unlockpt`,
//! `ptsname`; raw termios so bytes pass unchanged: no echo, no CR/LF translation).

use std::io;
use std::os::fd::{AsFd, OwnedFd};

use rustix::fs::{Mode, OFlags};
use rustix::pty::OpenptFlags;
use rustix::termios::{OptionalActions, tcgetattr, tcsetattr};

use super::EmulatorError;

/// The master side (the emulator's) and one slave descriptor the emulator keeps open, so that
/// the master never sees a hang-up while the driver opens and closes the slave.
pub(super) struct Pty {
    pub master: OwnedFd,
    pub _slave: OwnedFd,
    pub path: String,
}

fn step(step: &'static str) -> impl FnOnce(rustix::io::Errno) -> EmulatorError {
    move |e| EmulatorError::Pty {
        step,
        source: io::Error::from(e),
    }
}

fn make_raw(fd: impl AsFd, what: &'static str) -> Result<(), EmulatorError> {
    let mut t = tcgetattr(&fd).map_err(step(what))?;
    t.make_raw();
    tcsetattr(&fd, OptionalActions::Now, &t).map_err(step(what))
}

/// Opens a new pty pair: master non-blocking, both sides raw.
pub(super) fn open_raw_pty() -> Result<Pty, EmulatorError> {
    let master =
        rustix::pty::openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY | OpenptFlags::CLOEXEC)
            .map_err(step("openpt"))?;
    rustix::pty::grantpt(&master).map_err(step("grantpt"))?;
    rustix::pty::unlockpt(&master).map_err(step("unlockpt"))?;
    let name = rustix::pty::ptsname(&master, Vec::new()).map_err(step("ptsname"))?;
    let path = name.into_string().map_err(|_| EmulatorError::Pty {
        step: "ptsname",
        source: io::Error::new(io::ErrorKind::InvalidData, "slave path is not UTF-8"),
    })?;
    let slave = rustix::fs::open(
        path.as_str(),
        OFlags::RDWR | OFlags::NOCTTY | OFlags::CLOEXEC | OFlags::NONBLOCK,
        Mode::empty(),
    )
    .map_err(step("open slave"))?;
    make_raw(&slave, "raw mode (slave)")?;
    make_raw(&master, "raw mode (master)")?;
    let flags = rustix::fs::fcntl_getfl(&master).map_err(step("fcntl"))?;
    rustix::fs::fcntl_setfl(&master, flags | OFlags::NONBLOCK).map_err(step("fcntl"))?;
    Ok(Pty {
        master,
        _slave: slave,
        path,
    })
}

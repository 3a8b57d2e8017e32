//! The server's connections, bounded: at most [`MAX_CONNECTIONS`] open at once (the next ones wait in
//! the kernel's queue, which costs the editor no descriptor), and each closed once it has waited
//! [`IDLE`] on its client with not a byte either way: a client that sends nothing, sends its request
//! slowly, or never reads the reply holds its connection no longer than that. A request being
//! handled (an adaptation that takes a while) is the editor's wait, not the client's, and never
//! counts.

use axum::extract::connect_info::Connected;
use axum::serve::IncomingStream;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// The connections open at once: a browser opens six at most; what is past that waits. Far below the
/// fewest open files orchestrate runs with (64), so that a flood leaves the run its pipes and files.
pub const MAX_CONNECTIONS: usize = 32;

/// How long a connection may wait on its client. The event stream writes more often (see
/// `runs::KEEP_ALIVE`).
pub const IDLE: Duration = Duration::from_secs(10);

/// The loopback listener, handing out at most [`MAX_CONNECTIONS`] connections at a time.
pub struct Listener {
    inner: TcpListener,
    slots: Arc<Semaphore>,
}

impl Listener {
    pub fn new(inner: TcpListener) -> Listener {
        Listener { inner, slots: Arc::new(Semaphore::new(MAX_CONNECTIONS)) }
    }
}

impl axum::serve::Listener for Listener {
    type Io = Connection;
    type Addr = std::net::SocketAddr;

    async fn accept(&mut self) -> (Connection, std::net::SocketAddr) {
        let slot = self.slots.clone().acquire_owned().await.expect("the semaphore is never closed");
        loop {
            match self.inner.accept().await {
                Ok((stream, address)) => return (Connection::new(stream, slot), address),
                // No descriptor left (EMFILE), or a connection gone before it was accepted: a moment
                // later there may be.
                Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
            }
        }
    }

    fn local_addr(&self) -> io::Result<std::net::SocketAddr> {
        self.inner.local_addr()
    }
}

/// How many requests of a connection are being handled (at most one: HTTP/1.1 answers in order),
/// shared by the connection and its requests' handling (`requests::handling`).
#[derive(Clone, Default)]
pub struct Activity(Arc<AtomicUsize>);

/// A request being handled, until dropped.
pub struct Handling(Activity);

impl Activity {
    pub fn handling(&self) -> Handling {
        self.0.fetch_add(1, Ordering::SeqCst);
        Handling(self.clone())
    }

    fn busy(&self) -> bool {
        self.0.load(Ordering::SeqCst) > 0
    }
}

impl Drop for Handling {
    fn drop(&mut self) {
        (self.0).0.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Connected<IncomingStream<'_, Listener>> for Activity {
    fn connect_info(stream: IncomingStream<'_, Listener>) -> Activity {
        stream.io().activity.clone()
    }
}

/// One connection: its slot among [`MAX_CONNECTIONS`], and when its wait on the client ends.
pub struct Connection {
    stream: TcpStream,
    _slot: OwnedSemaphorePermit,
    activity: Activity,
    deadline: Pin<Box<tokio::time::Sleep>>,
}

impl Connection {
    fn new(stream: TcpStream, slot: OwnedSemaphorePermit) -> Connection {
        let deadline = Box::pin(tokio::time::sleep(IDLE));
        Connection { stream, _slot: slot, activity: Activity::default(), deadline }
    }

    /// A byte went one way or the other: the wait starts anew.
    fn progressed(&mut self) {
        self.deadline.as_mut().reset(tokio::time::Instant::now() + IDLE);
    }

    /// The socket is not ready: pending, unless the client has been waited on for [`IDLE`].
    fn waiting<T>(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<T>> {
        if self.activity.busy() {
            self.progressed();
            return Poll::Pending;
        }
        match self.deadline.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                format!("the client sent and read nothing for {} s", IDLE.as_secs()),
            ))),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncRead for Connection {
    fn poll_read(self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &mut ReadBuf<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        match Pin::new(&mut this.stream).poll_read(cx, buf) {
            Poll::Pending => this.waiting(cx),
            ready => {
                this.progressed();
                ready
            }
        }
    }
}

impl AsyncWrite for Connection {
    fn poll_write(self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &[u8]) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        match Pin::new(&mut this.stream).poll_write(cx, buf) {
            Poll::Pending => this.waiting(cx),
            ready => {
                this.progressed();
                ready
            }
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().stream).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().stream).poll_shutdown(cx)
    }
}

//! The load generator of `bench/grpc.sh` and `bench/compare.sh`: a tonic client on loopback.
//!
//! - `multiply ADDR`: for `--secs` seconds (after a 1 s warm-up), `--in-flight` unary Multiply
//!   calls always in flight (64 by default: HTTP/2 streams spread over `--connections`
//!   connections), each task sending its next call as soon as its previous one is answered.
//!   Prints `multiply <addr> <RPCs/s> <p50 µs> <p99 µs> <errors>`.
//! - `convert ADDR`: one unary `Convert` of `--n` random matrices (seeded) to quaternions, the
//!   best of `--repeat` calls, timed from the start of the call to the decoded answer.
//! - `stream ADDR`: the same matrices through one `ConvertStream` in chunks of `--chunk`.
//!
//! `convert` and `stream` print `e2e <name> <N> <rotations/s>`, the line bench/report.py reads.
//! No timing is asserted anywhere; the client shares the machine's cores with the server.
//!
//!     cargo run --release -p versor-bench --bin grpc_load -- multiply http://127.0.0.1:50051 --secs 10

use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use tonic::transport::{Channel, Endpoint};

use versor::Rotation;
use versor::grpc::pb;
use versor::grpc::pb::versor_service_client::VersorServiceClient;

#[derive(Parser)]
struct Args {
    #[command(subcommand)]
    mode: Mode,
}

#[derive(Subcommand)]
enum Mode {
    Multiply {
        addr: String,
        #[arg(long, default_value_t = 10)]
        secs: u64,
        #[arg(long, default_value_t = 64)]
        in_flight: usize,
        #[arg(long, default_value_t = 4)]
        connections: usize,
    },
    Convert {
        addr: String,
        #[arg(long, default_value_t = 1_000_000)]
        n: usize,
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
    Stream {
        addr: String,
        #[arg(long, default_value_t = 1_000_000)]
        n: usize,
        #[arg(long, default_value_t = 50_000)]
        chunk: usize,
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
}

type Client = VersorServiceClient<Channel>;

async fn connect(addr: &str) -> Client {
    let channel = Endpoint::from_shared(addr.to_owned())
        .expect("a URL such as http://127.0.0.1:50051")
        .tcp_nodelay(true)
        .connect()
        .await
        .unwrap_or_else(|e| panic!("cannot connect to {addr}: {e}"));
    VersorServiceClient::new(channel)
        .max_decoding_message_size(usize::MAX)
        .max_encoding_message_size(usize::MAX)
}

fn multiply_request() -> pb::MultiplyRequest {
    let q = |w, x, y, z| Some(pb::Quaternion { w, x, y, z });
    pb::MultiplyRequest { a: q(1.0, 1.0, 0.0, 0.0), b: q(2.0, 0.0, -3.464_101_615_137_754_4, 0.0) }
}

async fn multiply(addr: &str, secs: u64, in_flight: usize, connections: usize) {
    let mut clients = Vec::new();
    for _ in 0..connections.max(1) {
        clients.push(connect(addr).await);
    }
    let warm_up = Instant::now() + Duration::from_secs(1);
    let end = warm_up + Duration::from_secs(secs);
    let tasks: Vec<_> = (0..in_flight)
        .map(|i| {
            let mut client = clients[i % clients.len()].clone();
            tokio::spawn(async move {
                let (mut latencies, mut errors) = (Vec::new(), 0u64);
                loop {
                    let start = Instant::now();
                    if start >= end {
                        break;
                    }
                    let ok = client.multiply(multiply_request()).await.is_ok();
                    if start >= warm_up {
                        latencies.push(start.elapsed().as_micros() as u32);
                        errors += u64::from(!ok);
                    }
                }
                (latencies, errors)
            })
        })
        .collect();
    let (mut all, mut errors) = (Vec::new(), 0);
    for t in tasks {
        let (l, e) = t.await.expect("load task");
        all.extend(l);
        errors += e;
    }
    all.sort_unstable();
    let pct = |p: f64| all.get(((all.len() as f64 * p) as usize).min(all.len().saturating_sub(1)));
    println!(
        "multiply {addr} {:.0} {} {} {errors}",
        all.len() as f64 / secs as f64,
        pct(0.50).copied().unwrap_or(0),
        pct(0.99).copied().unwrap_or(0),
    );
}

/// `n` seeded random rotations as row-major matrices, flat.
fn matrices(n: usize) -> Vec<f64> {
    Rotation::random(7, n).into_iter().flat_map(|r| r.to_matrix().into_iter().flatten()).collect()
}

fn convert_request(data: Vec<f64>) -> pb::ConvertRequest {
    pb::ConvertRequest {
        from: pb::Representation::Matrix.into(),
        to: pb::Representation::Quaternion.into(),
        data,
        ..Default::default()
    }
}

async fn convert(addr: &str, n: usize, repeat: usize) {
    let mut client = connect(addr).await;
    let data = matrices(n);
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let request = convert_request(data.clone());
        let start = Instant::now();
        let answer = client.convert(request).await.expect("Convert").into_inner();
        best = best.min(start.elapsed().as_secs_f64());
        assert_eq!(answer.data.len(), 4 * n);
    }
    println!("e2e grpc_convert_matrix_to_quaternion {n} {:.0}", n as f64 / best);
}

async fn stream(addr: &str, n: usize, chunk: usize, repeat: usize) {
    let mut client = connect(addr).await;
    let data = matrices(n);
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let requests: Vec<_> = data
            .chunks(9 * chunk.max(1))
            .map(|c| pb::ConvertStreamRequest { chunk: Some(convert_request(c.to_vec())) })
            .collect();
        let start = Instant::now();
        let mut answers = client
            .convert_stream(tokio_stream::iter(requests))
            .await
            .expect("ConvertStream")
            .into_inner();
        let mut numbers = 0;
        while let Some(answer) = answers.message().await.expect("a chunk") {
            numbers += answer.chunk.map_or(0, |c| c.data.len());
        }
        best = best.min(start.elapsed().as_secs_f64());
        assert_eq!(numbers, 4 * n);
    }
    println!("e2e grpc_convert_stream_matrix_to_quaternion {n} {:.0}", n as f64 / best);
}

#[tokio::main]
async fn main() {
    match Args::parse().mode {
        Mode::Multiply { addr, secs, in_flight, connections } => {
            multiply(&addr, secs, in_flight, connections).await;
        }
        Mode::Convert { addr, n, repeat } => convert(&addr, n, repeat).await,
        Mode::Stream { addr, n, chunk, repeat } => stream(&addr, n, chunk, repeat).await,
    }
}

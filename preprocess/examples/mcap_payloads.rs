//! Benchmark helper: writes the decompressed payload of every message of MCAP files to one
//! file, so `zstd` can be timed on the same bytes mvprep decompresses (see scripts/bench.sh).
//! Run: `cargo run --release -p mvdata-preprocess --example mcap_payloads -- OUT FILE...`.

use std::io::Write;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .ok_or_else(|| anyhow::anyhow!("usage: mcap_payloads OUT FILE..."))?;
    let mut writer = std::io::BufWriter::new(fs_err::File::create(&out)?);
    for path in args {
        let bytes = fs_err::read(&path)?;
        for message in mcap::MessageStream::new(&bytes)? {
            writer.write_all(&message?.data)?;
        }
    }
    writer.flush()?;
    Ok(())
}

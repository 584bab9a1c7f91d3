//! A guard in front of the LSP transport. tower-lsp-server stops reading its input after the
//! first message it cannot decode (the framed stream ends on a decoding error), so one
//! malformed message from a client would end the session. This reader checks every frame
//! first: a body that is not JSON is replaced by a notification the server ignores (and logs),
//! and bytes that are no frame at all are skipped up to the next `Content-Length` header.

use tokio::io::{AsyncBufReadExt, AsyncRead, AsyncReadExt, AsyncWriteExt, BufReader};

/// The most a single message may hold (a 3.5 MB model file sent in `didOpen` fits easily).
const MAX_MESSAGE_BYTES: usize = 256 * 1024 * 1024;

/// Reads LSP frames from `input` and writes the well-formed ones (and a placeholder for each
/// malformed one) to the returned reader.
pub fn guarded<R>(input: R) -> impl AsyncRead + Unpin + Send
where
    R: AsyncRead + Unpin + Send + 'static,
{
    let (reader, mut writer) = tokio::io::duplex(1 << 20);
    tokio::spawn(async move {
        let mut input = BufReader::new(input);
        loop {
            let mut length: Option<usize> = None;
            let mut header_line = String::new();
            // Headers, up to the blank line.
            loop {
                header_line.clear();
                match input.read_line(&mut header_line).await {
                    Ok(0) | Err(_) => return,
                    Ok(_) => {}
                }
                let line = header_line.trim_end();
                if line.is_empty() {
                    if length.is_some() {
                        break;
                    }
                    continue;
                }
                if let Some(value) = line
                    .split_once(':')
                    .filter(|(name, _)| name.trim().eq_ignore_ascii_case("content-length"))
                    .map(|(_, value)| value.trim())
                {
                    length = value
                        .parse::<usize>()
                        .ok()
                        .filter(|n| *n <= MAX_MESSAGE_BYTES);
                }
            }
            let Some(length) = length else {
                continue;
            };
            let mut body = vec![0u8; length];
            if input.read_exact(&mut body).await.is_err() {
                return;
            }
            let body = if serde_json::from_slice::<serde_json::Value>(&body).is_ok() {
                body
            } else {
                eprintln!("anyscript-lsp: ignored a message that is not JSON ({length} bytes)");
                br#"{"jsonrpc":"2.0","method":"$/anyscript/malformedMessage","params":null}"#
                    .to_vec()
            };
            let header = format!("Content-Length: {}\r\n\r\n", body.len());
            if writer.write_all(header.as_bytes()).await.is_err()
                || writer.write_all(&body).await.is_err()
            {
                return;
            }
        }
    });
    reader
}

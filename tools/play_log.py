#!/usr/bin/env python3
"""Play a touch log to `tcpcal record` over TCP, as a generated robot program would.

    tools/play_log.py LOG.csv [--to HOST:PORT] [--run RUNID] [--drop-after N]
                      [--delay-s S]

LOG.csv is a touch log in the README's format, e.g. the export of
`tcpcal simulate SCENARIO.toml --export LOG.csv`. The script speaks the recorder
protocol v1 (docs/recorder-protocol.md): it sends

    # tcpcal-program: version=play scenario=NAME target=play run=RUNID
    # expected_touches=N
    the log's comment lines (radii, truth, ...)
    the log's header with `seq` put first
    one row per touch, `seq` = 1, 2, 3, ...
    # end

`--drop-after N` closes the connection after N rows and reconnects, resending
everything from the start, as a program does after a dropped connection (the
recorder must write every row once). `--delay-s` waits between rows (to watch the
progress). A log that already has a `seq` column keeps it. A log with `kind=locate`
rows is refused: answering a `# locate:` request needs the stylus's nominal TCP and
the nominal centre, which a touch log does not hold.

Standard library only (Python 3.8+). Exit status 0 when the recorder accepted the
connection to the end, 1 on a socket error, 2 on bad input.
"""

import argparse
import hashlib
import os
import socket
import sys
import time


def fail(message, status=2):
    """Print `message` on stderr and exit with `status`."""
    print(f"play_log.py: {message}", file=sys.stderr)
    sys.exit(status)


def read_log(path):
    """The comment lines, the header fields and the data rows of the touch log at `path`."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = [line.rstrip("\r\n") for line in f]
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    comments, header, rows = [], None, []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text:
            continue
        if text.startswith("#"):
            if text == "# end" or text.startswith("# tcpcal-program:"):
                continue
            comments.append(text)
        elif header is None:
            header = [c.strip() for c in text.split(",")]
        else:
            fields = [c.strip() for c in text.split(",")]
            if len(fields) != len(header):
                fail(f"{path}:{number}: {len(fields)} fields, the header has {len(header)}")
            rows.append((number, fields))
    if header is None:
        fail(f"{path}: no header line")
    lower = [c.lower() for c in header]
    if "kind" in lower:
        kind = lower.index("kind")
        for number, fields in rows:
            if fields[kind].lower() == "locate":
                fail(f"{path}:{number}: a `locate` row; this player cannot answer `# locate:`")
    return comments, header, rows


def messages(path, run):
    """Every line the program sends for the log at `path`, in order."""
    comments, header, rows = read_log(path)
    name = os.path.splitext(os.path.basename(path))[0].replace(" ", "_")
    out = [
        f"# tcpcal-program: version=play scenario={name} target=play run={run}",
        f"# expected_touches={len(rows)}",
    ]
    out.extend(comments)
    has_seq = header[0].lower() == "seq"
    out.append(",".join(header if has_seq else ["seq"] + header))
    for seq, (_, fields) in enumerate(rows, start=1):
        out.append(",".join(fields if has_seq else [str(seq)] + fields))
    out.append("# end")
    return out, len(rows)


def address(text):
    """HOST:PORT as a (host, port) pair."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        fail(f"--to {text}: expected HOST:PORT")
    return host or "127.0.0.1", int(port)


def send(lines, to, rows_before_drop, delay):
    """Send `lines` on a new connection to `to`; stop (closing it) after
    `rows_before_drop` rows when that is not None."""
    with socket.create_connection(to, timeout=30) as s:
        rows = 0
        for line in lines:
            s.sendall((line + "\n").encode("utf-8"))
            if line[:1].isdigit():
                rows += 1
                if delay:
                    time.sleep(delay)
                if rows_before_drop is not None and rows >= rows_before_drop:
                    print(f"play_log.py: dropped the connection after {rows} rows", file=sys.stderr)
                    return
        s.shutdown(socket.SHUT_WR)
        s.settimeout(60)
        while s.recv(4096):
            pass


def main():
    """Parse the arguments and play the log."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", help="a touch log (CSV), e.g. from `tcpcal simulate --export`")
    parser.add_argument("--to", default="127.0.0.1:30002", help="the recorder's HOST:PORT")
    parser.add_argument("--run", help="the run id (default: a hash of the log's text)")
    parser.add_argument("--drop-after", type=int, help="drop the connection after N rows, then reconnect")
    parser.add_argument("--delay-s", type=float, default=0.0, help="seconds between rows")
    args = parser.parse_args()
    run = args.run
    if run is None:
        with open(args.log, "rb") as f:
            run = hashlib.sha256(f.read()).hexdigest()[:16]
    lines, count = messages(args.log, run)
    to = address(args.to)
    try:
        if args.drop_after is not None:
            if args.drop_after < 1:
                fail("--drop-after must be at least 1")
            send(lines, to, args.drop_after, args.delay_s)
            time.sleep(0.5)  # the recorder replaces a connection silent for 0.2 s
        send(lines, to, None, args.delay_s)
    except OSError as e:
        fail(f"{args.to}: {e}", status=1)
    print(f"play_log.py: sent {count} rows to {args.to} (run {run})", file=sys.stderr)


if __name__ == "__main__":
    main()

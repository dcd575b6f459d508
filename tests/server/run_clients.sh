#!/usr/bin/env bash
# tendril serve on a free loopback port, against real sockets: the C++ example client, then the
# Python robot client (two clients in turn, the second closing the loop through a simulated robot),
# a batch of malformed requests and a client that sends and vanishes, after each of which the
# server still answers; a second server on the same address is refused (exit 1); a malformed
# address is refused; SIGTERM stops the server cleanly (exit 0).
set -euo pipefail
cli=$1; client=$2; python=$3; source_dir=$4
tmp=$(mktemp -d)
server_pid=
cleanup() { [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
scene=$source_dir/scenes/finger/control.yaml

"$cli" serve "$scene" --bind 'tcp://127.0.0.1:*' > "$tmp/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 100); do grep -q " on tcp://" "$tmp/server.log" && break; sleep 0.1; done
address=$(grep -o "tcp://127.0.0.1:[0-9]*" "$tmp/server.log" | head -1)
[ -n "$address" ] || { echo "the server did not start:"; cat "$tmp/server.log"; exit 1; }
echo "server at $address"

"$client" "$address" 5 > "$tmp/cpp.txt"
grep -q "period 5: command" "$tmp/cpp.txt" || { echo "C++ client:"; cat "$tmp/cpp.txt"; exit 1; }
PYTHONPATH=${PYTHONPATH:-} "$python" "$source_dir/examples/server/robot_client.py" "$address" --periods 40 > "$tmp/py.txt" \
  || { echo "Python robot client:"; cat "$tmp/py.txt"; exit 1; }
cat "$tmp/py.txt"

# malformed requests, then a client that sends a request and vanishes, then a good request
"$python" - "$address" <<'PY'
import json, sys, zmq
ctx = zmq.Context()
def client():
    s = ctx.socket(zmq.REQ); s.setsockopt(zmq.RCVTIMEO, 10000); s.setsockopt(zmq.LINGER, 0); s.connect(sys.argv[1]); return s
s = client()
bad = [b"", b"{", b"\xff\xfe", b"[1]", b'{"v": 9, "type": "hello"}', b'{"v": 1, "type": "warp"}',
       b'{"v": 1, "type": "measure", "lengths": ["x"]}', b" " * (2 << 20)]
for m in bad:
    s.send(m)
    r = json.loads(s.recv())
    assert r["ok"] is False and r["error"]["code"], r
s.send_multipart([b'{"v": 1, "type": "hello"}', b"second part"])
r = json.loads(s.recv()); assert r["ok"] is False and r["error"]["code"] == "bad_message", r
gone = client(); gone.send(b'{"v": 1, "type": "get_state"}'); gone.close()   # never reads its reply
s.send(b'{"v": 1, "type": "get_state"}')
r = json.loads(s.recv()); assert r["ok"] and r["periods"] > 0, r
print("malformed batch and a vanished client: the server still answers")
PY

# the same address again: refused
if "$cli" serve "$scene" --bind "$address" > "$tmp/second.log" 2>&1; then echo "a second server bound $address"; exit 1; fi
grep -q "in use" "$tmp/second.log" || { echo "unclear message:"; cat "$tmp/second.log"; exit 1; }
if "$cli" serve "$scene" --bind "nonsense://here" > "$tmp/bad.log" 2>&1; then echo "a malformed address was accepted"; exit 1; fi
grep -q "\-\-bind nonsense://here: cannot bind" "$tmp/bad.log" || { cat "$tmp/bad.log"; exit 1; }

# a shutdown request: its reply arrives, then the server exits 0
"$cli" serve "$scene" --bind 'tcp://127.0.0.1:*' > "$tmp/second_server.log" 2>&1 &
second=$!
for _ in $(seq 100); do grep -q " on tcp://" "$tmp/second_server.log" && break; sleep 0.1; done
second_address=$(grep -o "tcp://127.0.0.1:[0-9]*" "$tmp/second_server.log" | head -1)
"$python" - "$second_address" <<'PY'
import json, sys, zmq
s = zmq.Context().socket(zmq.REQ); s.setsockopt(zmq.RCVTIMEO, 10000); s.setsockopt(zmq.LINGER, 0); s.connect(sys.argv[1])
s.send(b'{"v": 1, "type": "shutdown"}')
r = json.loads(s.recv()); assert r["ok"] is True and r["type"] == "shutdown", r
print("shutdown request answered")
PY
wait "$second" || { echo "the server exited non-zero after a shutdown request"; cat "$tmp/second_server.log"; exit 1; }
grep -q "stopped (shutdown request)" "$tmp/second_server.log" || { cat "$tmp/second_server.log"; exit 1; }

kill -TERM "$server_pid"
wait "$server_pid"; rc=$?
server_pid=
[ $rc -eq 0 ] || { echo "the server exited $rc on SIGTERM"; exit 1; }
grep -q "stopped (signal)" "$tmp/server.log" || { cat "$tmp/server.log"; exit 1; }
echo "tendril serve: clients, errors, refusals and shutdown ok"

#!/usr/bin/env bash
# Access control end to end (issue 12): throwaway certificates made here with openssl; the server
# requires a client certificate signed by its CA (mTLS) and a bearer token. A flight with both
# passes; without the client certificate, with a certificate of another CA, or with a wrong
# token the session is refused; plaintext is refused; a token without TLS is refused at start.
#   usage: tls_integration.sh SERVER_EXE SIM_EXE
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server_exe=$(realpath "$1") sim_exe=$(realpath "$2")
work=$(mktemp -d)
pid=""
trap '[[ -n $pid ]] && kill $pid 2>/dev/null; rm -rf "$work"' EXIT
cd "$work"
make_ca() {  # name
  openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj "/CN=$1" -keyout "$1.key" -out "$1.pem" 2>/dev/null
}
make_cert() {  # name ca san
  openssl req -newkey rsa:2048 -nodes -subj "/CN=$1" -keyout "$1.key" -out "$1.csr" 2>/dev/null
  printf "subjectAltName=%s\n" "$3" > "$1.ext"
  openssl x509 -req -in "$1.csr" -CA "$2.pem" -CAkey "$2.key" -CAcreateserial -days 1 -extfile "$1.ext" -out "$1.pem" 2>/dev/null
}
make_ca ca
make_ca other-ca
make_cert server ca "IP:127.0.0.1,DNS:localhost"
make_cert client ca "DNS:client"
make_cert stranger other-ca "DNS:stranger"
echo "s3cret-$RANDOM$RANDOM" > token
echo "wrong" > wrong-token

# A token without TLS would travel in the clear: refused at start.
if "$server_exe" --listen 127.0.0.1:0 --metrics "" --token-file token >start.log 2>&1; then
  echo "the server started with a token but no TLS"; exit 1
fi
grep -q "need --tls-cert" start.log

source "$here/support/start_server.sh"
launch() {
  exec "$server_exe" --listen 127.0.0.1:$port --metrics "" --threads 2 --tls-cert server.pem --tls-key server.key \
    --tls-client-ca ca.pem --token-file token
}
start_server server.log
grep -q "mTLS +token" server.log || { cat server.log; exit 1; }

fly() { "$sim_exe" --server 127.0.0.1:$port --waypoints 2 --track-seed 5 --rollouts 128 "$@"; }
fly --tls-ca ca.pem --tls-cert client.pem --tls-key client.key --token-file token --require-success > ok.log 2>&1 ||
  { cat ok.log; tail server.log; exit 1; }
refused() {  # what, expected gRPC code, flags...
  local what=$1 code=$2; shift 2
  if fly "$@" --require-success > refused.log 2>&1; then echo "flew $what"; exit 1; fi
  grep -qE "(session rejected|no session): .*\(code $code\)" refused.log || { echo "$what: not refused with code $code"; cat refused.log; exit 1; }
  echo "refused: $what (code $code)"
}
# No handshake without a client certificate of the CA: the transport fails (UNAVAILABLE, 14).
refused "without a client certificate" 14 --tls-ca ca.pem --token-file token
refused "with another CA's certificate" 14 --tls-ca ca.pem --tls-cert stranger.pem --tls-key stranger.key --token-file token
refused "in plaintext" 14
# A good handshake and a bad token: UNAUTHENTICATED (16), from the auth metadata processor.
refused "with a wrong token" 16 --tls-ca ca.pem --tls-cert client.pem --tls-key client.key --token-file wrong-token
refused "without a token" 16 --tls-ca ca.pem --tls-cert client.pem --tls-key client.key
kill -TERM $pid
wait $pid
pid=""
echo "tls_integration: mTLS and token checks passed"

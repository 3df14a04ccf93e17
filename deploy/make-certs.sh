#!/usr/bin/env bash
# A lab CA and a router certificate for Zenoh over TLS (deploy/zenoh/router-tls.json5).
#   deploy/make-certs.sh HOSTNAME [OUT_DIR]     (default OUT_DIR: deploy/zenoh/certs)
# HOSTNAME is the name clients connect to (tls/HOSTNAME:7447); localhost and 127.0.0.1 are
# always in the certificate too. Keys stay on the machine that runs this; keep them out of git.
set -euo pipefail
host=${1:?usage: make-certs.sh HOSTNAME [OUT_DIR]}
out=${2:-deploy/zenoh/certs}
mkdir -p "$out"
openssl req -x509 -newkey rsa:2048 -nodes -days 825 -subj "/CN=afford lab CA" \
  -keyout "$out/ca.key" -out "$out/ca.crt" 2>/dev/null
openssl req -newkey rsa:2048 -nodes -subj "/CN=$host" \
  -keyout "$out/router.key" -out "$out/router.csr" 2>/dev/null
printf 'subjectAltName=DNS:%s,DNS:localhost,IP:127.0.0.1\n' "$host" > "$out/router.ext"
openssl x509 -req -in "$out/router.csr" -CA "$out/ca.crt" -CAkey "$out/ca.key" \
  -CAcreateserial -days 825 -extfile "$out/router.ext" -out "$out/router.crt" 2>/dev/null
rm -f "$out/router.csr" "$out/router.ext" "$out/ca.srl"
chmod 600 "$out/ca.key" "$out/router.key"
echo "wrote $out/ca.crt, $out/router.crt, $out/router.key (CA key: $out/ca.key)"

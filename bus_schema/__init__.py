"""The bus contract: every key expression and every message type, and nothing else.

keys.py names the ports, arrays.py codes n-d arrays, errors.py is the one error reply,
header.py the envelope of published messages, rpc.py the request/reply conventions,
codec.py typed MessagePack with field-naming errors, registry.py the port registry.
"""

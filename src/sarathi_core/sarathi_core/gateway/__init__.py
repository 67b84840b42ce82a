"""The gateway: Sarathi over HTTP/JSON and a WebSocket, with an OpenAPI spec (thesis 5.7's
language-independent interface, done with REST instead of SOAP).

Pure parts (no rclpy): `errors` (Sarathi's errors as HTTP answers), `models` (the request and
response bodies and their conversion from the client library's types), `jobs` (long operations
by id), `stream` (the WebSocket fan-out) and `app` (the FastAPI application). The thin node part,
`node`, is the `gateway` component: it owns a client of the running system and serves the app
with uvicorn in a thread of its own.
"""

// Sarathi from Node.js (18 or later), through the gateway, with nothing but the built-in fetch.
//
//   ./sarathi up &                      # with a gateway (docs/gateway.md: how to add it to a config)
//   node examples/gateway_client.mjs    # SARATHI_GATEWAY=http://127.0.0.1:8470, SARATHI_TOKEN if one is set
//
// It reads the system's status, plans a path to KUKA's home position and executes the plan by its
// job id, then moves the tcp to a pose in one move_to (planned, timed and executed), following each
// job until it ends. Units are SI: rad, m, s; quaternions (x, y, z, w).

const BASE = process.env.SARATHI_GATEWAY ?? "http://127.0.0.1:8470";
const TOKEN = process.env.SARATHI_TOKEN ?? "";
const HOME = [0.0, -Math.PI / 2, Math.PI / 2, 0.0, Math.PI / 2, 0.0]; // rad
const VIA = [0.6, -1.3, 1.6, 0.0, 0.9, 0.0]; // rad

async function call(method, path, body) {
  const headers = { "Content-Type": "application/json" };
  if (TOKEN) headers.Authorization = `Bearer ${TOKEN}`;
  const response = await fetch(BASE + path, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const answer = await response.json();
  if (!response.ok) {
    // every error carries Sarathi's code, message and hint
    throw new Error(`${method} ${path}: ${response.status} ${answer.code_name}: ${answer.message} (hint: ${answer.hint})`);
  }
  return answer;
}

// A long operation answers 202 with a job at once; follow it until it ends (or use the WebSocket /v1/stream).
async function finished(job) {
  let last = "";
  while (job.state === "running") {
    await new Promise((resolve) => setTimeout(resolve, 100));
    job = await call("GET", job.href);
    const stage = job.feedback ? `${job.feedback.stage} ${(100 * job.feedback.progress).toFixed(0)} %` : "";
    if (stage && stage !== last) console.log(`  ${job.kind} ${job.id}: ${stage}`);
    last = stage;
  }
  if (job.state !== "succeeded") {
    throw new Error(`${job.kind} ${job.state}: ${job.error?.message} (hint: ${job.error?.hint})`);
  }
  return job.result;
}

const status = await call("GET", "/v1/status");
for (const c of status.components) console.log(`${c.name.padEnd(22)} ${c.lifecycle_state.padEnd(9)} ${c.plugin}`);

// plan to home, then execute the plan by its job id
const plan = await call("POST", "/v1/plan", { key_points: [{ type: "joint", positions_rad: HOME }] });
const path = await finished(plan);
console.log(`planned ${path.path_rad.length} waypoints in ${path.planning_time_s.toFixed(3)} s (${path.planner})`);
const executed = await finished(await call("POST", "/v1/execute", { job: plan.id, velocity_scaling: 0.5 }));
console.log(`executed in ${executed.execution_time_s.toFixed(2)} s, final error ${executed.final_error_rad.toExponential(2)} rad`);

// the tcp pose of VIA, then a move_to that pose
const tcp = await call("POST", "/v1/fk", { positions_rad: VIA });
const moved = await finished(
  await call("POST", "/v1/move_to", {
    key_points: [{ type: "pose", xyz_m: tcp.xyz_m, quat_xyzw: tcp.quat_xyzw }],
    velocity_scaling: 0.5,
  }),
);
const where = await call("GET", "/v1/position");
console.log(
  `arrived: planned ${moved.planning_time_s.toFixed(3)} s, moved ${moved.execution_time_s.toFixed(2)} s, ` +
    `tcp at [${where.pose.xyz_m.map((v) => v.toFixed(3)).join(", ")}] m`,
);

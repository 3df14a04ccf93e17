// The console's page: the Kinect's image with perception's boxes and the language's
// names, the services, a conversation, the plan and the collection. Everything the bus
// says is put on the page as text (textContent), never as HTML.
"use strict";

const state = { frames: 0, fps: 0, boxes: [], status: null, pending: null, bitmap: null,
                worker: null, depth: false, answers: 0, socket: null };
window.afford = state;  // read by the browser tests

const canvas = document.getElementById("image");
const ctx = canvas.getContext("2d");
const $ = (id) => document.getElementById(id);

function el(tag, text, cls) {
  const node = document.createElement(tag);
  if (text !== undefined) node.textContent = String(text);
  if (cls) node.className = cls;
  return node;
}

// --- the image and its boxes ---------------------------------------------------------

const EDGES = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
               [0, 4], [1, 5], [2, 6], [3, 7]];

function draw() {
  if (state.bitmap) ctx.drawImage(state.bitmap, 0, 0, canvas.width, canvas.height);
  ctx.lineWidth = 2;
  ctx.font = "13px system-ui, sans-serif";
  for (const box of state.boxes) {
    if (!box.corners.length) continue;
    ctx.strokeStyle = box.hidden ? "#aaa" : box.number >= 0 ? "#3f6" : "#fc3";
    ctx.setLineDash(box.hidden ? [6, 4] : []);  // not seen now: where it was last seen
    ctx.beginPath();
    for (const [a, b] of EDGES) {
      ctx.moveTo(box.corners[a][0], box.corners[a][1]);
      ctx.lineTo(box.corners[b][0], box.corners[b][1]);
    }
    ctx.stroke();
    ctx.setLineDash([]);
    const text = box.hidden ? `${box.text} (hidden)` : box.text;
    const width = ctx.measureText(text).width + 8;
    const x = Math.max(0, Math.min(canvas.width - width, box.u - width / 2));
    const y = Math.max(16, box.v - 6);
    ctx.fillStyle = "rgba(0,0,0,0.65)";
    ctx.fillRect(x, y - 14, width, 18);
    ctx.fillStyle = "#fff";
    ctx.fillText(text, x + 4, y);  // canvas text: never parsed as HTML
  }
}

function showObjects() {
  const body = $("objects").querySelector("tbody");
  body.replaceChildren();
  const labelled = state.boxes.filter((b) => b.number >= 0)
    .sort((a, b) => a.number - b.number);
  for (const box of labelled) {
    const row = el("tr");
    row.dataset.number = box.number;
    row.dataset.u = box.u;
    row.dataset.v = box.v;
    row.append(el("td", box.hidden ? `${box.number} (not seen now)` : box.number));
    const sure = box.certainty === "sure" ? "" : ` (${box.certainty})`;
    row.append(el("td", box.noun ? `${box.noun} ${Math.round(100 * box.confidence)} %${sure}` : "-"));
    const adjectives = Object.values(box.adjectives || {})
      .map(([word, p]) => `${word} ${Math.round(100 * p)} %`).join(", ");
    row.append(el("td", adjectives || "-"));
    body.append(row);
  }
}

// --- status ------------------------------------------------------------------------

function showStatus(status) {
  state.status = status;
  const list = $("services");
  list.replaceChildren();
  for (const service of status.services) {
    const item = el("li", service.name, "badge " + (service.up ? "up" : "down"));
    item.dataset.service = service.name;
    item.dataset.up = service.up;
    list.append(item);
  }
  const down = status.services.filter((s) => !s.up).map((s) => s.name);
  const banner = $("banner");
  if (down.length === status.services.length) {
    banner.textContent = "The stack is down: no service is alive (afford up starts it).";
  } else if (down.includes("language")) {
    banner.textContent = "The language service is not running: sentences cannot be answered until it is back.";
  } else if (down.length) {
    banner.textContent = "Not running: " + down.join(", ") + ".";
  }
  banner.hidden = down.length === 0;
  const select = $("worker");
  const workers = status.workers.length ? status.workers : ["main"];
  if (state.worker === null) state.worker = status.language_worker;
  const chosen = state.worker;
  select.replaceChildren(...workers.map((w) => {
    const option = el("option", w === status.language_worker ? `${w} (the language's)` : w);
    option.value = w;
    option.selected = w === chosen;
    return option;
  }));
  $("note").textContent = status.note || "";
  $("report-link").hidden = !status.report;
  const plan = $("plan");
  plan.replaceChildren(...status.plan.map((s) => el("li", s.done
    ? (s.step === 0 ? `no plan for the goal: ${s.reason}`
      : (s.success ? "the goal is reached" : "the goal is not reached") + ` after ${s.step} steps`)
    : `${s.behavior}: planned ${s.planned}, observed ${s.observed}` +
      (s.replanned ? " (re-planned)" : ""))));
  const c = status.collect;
  $("collect").textContent = c
    ? `${c.run}: ${c.done}/${c.total} at ${c.rate}/s` + (c.eta >= 0 && !c.finished ? `, ${Math.round(c.eta)} s left` : "") +
      (c.finished ? " (finished)" : "") + "; " +
      Object.entries(c.labels).map(([k, v]) => `${k} ${v}`).join(", ")
    : "none running";
}

// --- the live feed -------------------------------------------------------------------

let frameTimes = [];

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const socket = new WebSocket(`${scheme}://${location.host}/ws`);
  socket.binaryType = "blob";
  state.socket = socket;
  socket.onopen = () => {
    $("connection").textContent = "connected";
    $("connection").className = "badge up";
    if (state.worker !== null) sendView();
  };
  socket.onclose = (event) => {
    $("connection").textContent = event.reason === "token_required" ? "token needed" : "disconnected";
    $("connection").className = "badge down";
    if (event.reason !== "token_required") setTimeout(connect, 1000);
  };
  socket.onmessage = async (event) => {
    if (typeof event.data !== "string") {
      const bitmap = await createImageBitmap(event.data);
      if (state.bitmap) state.bitmap.close();
      state.bitmap = bitmap;
      state.frames += 1;
      const now = performance.now();
      frameTimes.push(now);
      frameTimes = frameTimes.filter((t) => now - t < 2000);
      state.fps = frameTimes.length / 2;
      $("rate").textContent = `${state.fps.toFixed(1)} frames/s`;
      draw();
      return;
    }
    const message = JSON.parse(event.data);
    if (message.type === "boxes") {
      state.boxes = message.objects;
      showObjects();
      draw();
    } else if (message.type === "status") {
      showStatus(message);
    } else if (message.type === "frame") {
      state.lastFrame = message;
    }
  };
}

function sendView() {
  if (state.socket && state.socket.readyState === WebSocket.OPEN) {
    state.socket.send(JSON.stringify({ type: "view", worker: state.worker, depth: state.depth }));
  }
}

$("worker").addEventListener("change", (e) => { state.worker = e.target.value; sendView(); });
$("depth").addEventListener("change", (e) => { state.depth = e.target.checked; sendView(); });

// --- the conversation ----------------------------------------------------------------

function say(who, text, cls) {
  const line = el("div", text, cls);
  $("conversation").append(line);
  $("conversation").scrollTop = $("conversation").scrollHeight;
  return line;
}

// After a miss, sentences the robot would understand: a click puts one in the box.
function showSuggestions(sentences) {
  if (!sentences.length) return;
  const line = el("div", "try: ", "suggestions");
  for (const sentence of sentences) {
    const button = el("button", sentence, "suggestion");
    button.type = "button";
    button.addEventListener("click", () => { $("text").value = sentence; $("text").focus(); });
    line.append(button);
  }
  $("conversation").append(line);
  $("conversation").scrollTop = $("conversation").scrollHeight;
}

// What "it", "again" and a reply to a question back refer to now.
function showContext(context) {
  if (!context) return;
  const parts = [];
  parts.push(context.it >= 0 ? `it: object ${context.it}` : "it: nothing yet");
  if (context.last) parts.push(`again: ${context.last}`);
  if (context.waiting) parts.push(`waiting for which one: ${context.waiting}`);
  $("context").textContent = parts.join(" \u00b7 ");
}

$("ask").addEventListener("submit", async (event) => {
  event.preventDefault();
  const input = $("text");
  const text = input.value.trim();
  if (!text) return;
  input.value = "";
  say("you", text, "you");
  const pending = say("robot", "...", "robot pending");
  const started = performance.now();
  let reply;
  try {
    const response = await fetch("/api/ask", {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ text }),
    });
    reply = await response.json();
  } catch (err) {
    reply = { status: "error", answer: `the console did not answer (${err})` };
  }
  pending.textContent = reply.answer;
  pending.className = `robot ${reply.status}`;
  pending.dataset.status = reply.status;
  if (reply.took_ms !== undefined) {
    pending.append(el("span", ` (${Math.round(reply.took_ms)} ms)`, "took"));
  }
  showSuggestions(reply.suggestions || []);
  showContext(reply.conversation);
  state.answers += 1;
  state.lastAnswer = { ...reply, page_ms: performance.now() - started };
});

connect();

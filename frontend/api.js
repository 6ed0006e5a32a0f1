// The service's REST API and event streams, as the dashboard uses them.

const API = "/api/v1";

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : JSON.stringify(detail));
    this.status = status;
    this.detail = detail;
  }

  // One line per problem: "field: message" for validation errors.
  lines() {
    if (!Array.isArray(this.detail)) return [String(this.message)];
    return this.detail.map((e) => {
      const where = (e.loc || []).filter((p) => p !== "body" && !["sweep", "analysis"].includes(p));
      return `${where.join(".") || "request"}: ${e.msg}`;
    });
  }
}

// The service's bearer token (BOGIE_TOKEN), if it has one: sent with every request. (Event
// streams cannot carry it: with closed reads, BOGIE_OPEN_READS=false, they are refused.)
let token = "";
export function setToken(value) {
  token = value.trim();
}

async function request(method, path, body) {
  const options = { method, headers: {} };
  if (token) options.headers.authorization = `Bearer ${token}`;
  if (body !== undefined) {
    options.headers["content-type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(API + path, options);
  if (response.status === 204) return null;
  const data = await response.json().catch(() => ({ detail: response.statusText }));
  if (!response.ok) throw new ApiError(response.status, data.detail);
  return data;
}

export const getJson = (path) => request("GET", path);
export const submitJob = (spec) => request("POST", "/jobs", spec);
export const cancelJob = (id) => request("DELETE", `/jobs/${id}`);

// Follow a job's records: onRecords(list) gets them in order (batched per animation frame),
// onEnd(end) once. EventSource reconnects by itself with Last-Event-ID; closing the returned
// function stops listening.
export function followJob(id, onRecords, onEnd) {
  const source = new EventSource(`${API}/jobs/${id}/events`);
  let waiting = [];
  let scheduled = false;
  let closed = false;
  const flush = () => {
    scheduled = false;
    if (closed) return;  // a batch that came before the caller stopped listening
    const batch = waiting;
    waiting = [];
    if (batch.length) onRecords(batch);
  };
  source.addEventListener("record", (event) => {
    waiting.push(JSON.parse(event.data));
    if (!scheduled) {
      scheduled = true;
      requestAnimationFrame(flush);
    }
  });
  source.addEventListener("end", (event) => {
    source.close();  // or EventSource would reconnect
    flush();
    if (!closed) onEnd(JSON.parse(event.data));
  });
  return () => {
    closed = true;
    source.close();
  };
}

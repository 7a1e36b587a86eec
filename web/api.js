// Calls to the versor HTTP API (POST /v1/{op}) on the page's own origin. Errors come back as
// ApiError carrying the API's problem+json `code`, `detail` and `field` (the request field it
// names, e.g. `q.x`, `matrix[1][2]`, `angle`), so the page can show them as the API said them.

export class ApiError extends Error {
  constructor(code, detail, status, field = null) {
    super(`${code}: ${detail}`);
    this.code = code;
    this.detail = detail;
    this.status = status;
    this.field = field;
  }
}

export async function call(op, body) {
  let resp;
  try {
    resp = await fetch(`/v1/${op}`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(body),
    });
  } catch (e) {
    throw new ApiError('unreachable', `the server did not answer (${e.message})`, 0);
  }
  const text = await resp.text();
  let json;
  try {
    json = JSON.parse(text);
  } catch {
    throw new ApiError('bad_response', `not JSON (HTTP ${resp.status})`, resp.status);
  }
  if (!resp.ok) {
    throw new ApiError(json.code ?? `http_${resp.status}`, json.detail ?? '', resp.status, json.field ?? null);
  }
  return json;
}

// A typed field as it goes on the wire: a finite number as a number, anything else as the text
// itself, so that the API (not the page) decides what is wrong with it and names the code.
export function wireNumber(text) {
  const t = text.trim();
  const n = Number(t);
  return t !== '' && Number.isFinite(n) ? n : t;
}

export function quat([w, x, y, z]) {
  return { w, x, y, z };
}

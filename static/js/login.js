// The sign-in page: trade the access token for the session cookie, then go back where the
// user was going (only ever a path on this site: an open redirect would help phishing).

/** The page to return to: a same-site path from ?next=, else the editor. */
export function safeNext(search) {
  const next = new URLSearchParams(search).get("next") || "/";
  // "//host" and "/\host" are other sites to a browser; only a plain path is followed.
  if (!next.startsWith("/") || next.startsWith("//") || next.startsWith("/\\")) return "/";
  return next;
}

async function signIn(event) {
  event.preventDefault();
  const error = document.getElementById("login-error");
  const button = document.getElementById("login-submit");
  const token = document.getElementById("login-token").value.trim();
  error.hidden = true;
  button.disabled = true;
  try {
    const response = await fetch("/api/auth/login", {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ token }),
    });
    if (response.ok) {
      window.location.assign(safeNext(window.location.search));
      return;
    }
    let message = `sign-in failed (HTTP ${response.status})`;
    try {
      const body = await response.json();
      if (body?.detail?.message) message = body.detail.message;
    } catch {
      // not JSON: keep the status line
    }
    error.textContent = message;
    error.hidden = false;
  } catch (err) {
    error.textContent = `the service did not answer: ${err.message}`;
    error.hidden = false;
  } finally {
    button.disabled = false;
  }
}

async function start() {
  document.getElementById("login-form").addEventListener("submit", signIn);
  // Already signed in, or no sign-in on this service (loopback): nothing to do here.
  try {
    const state = await (await fetch("/api/auth/session")).json();
    if (!state.auth_required || state.role) window.location.replace(safeNext(window.location.search));
  } catch {
    // the form still works
  }
}

start();

// The "Sign out" button of the top bar: shown only when this browser is signed in with the
// session cookie (the cookie is HttpOnly, so the service is asked who we are).

import { api } from "./api.js";

async function start() {
  const button = document.getElementById("btn-signout");
  if (!button) return;
  let state;
  try {
    state = await api.session();
  } catch {
    return; // a 401 has already sent the browser to the sign-in page
  }
  if (!state.auth_required || !state.role) return;
  button.hidden = false;
  button.title = `Signed in as ${state.role}: sign out of this browser`;
  button.addEventListener("click", async () => {
    try {
      await api.signOut();
    } finally {
      window.location.assign("/login.html");
    }
  });
}

start();

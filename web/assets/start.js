// The participant link /s/{study}: registers the participant (with Prolific's ids from the query
// string, so a returning participant resumes) and moves to their own page /p/{token}. The
// registration carries a random client_request_id kept for this tab (sessionStorage): a retry,
// a reload or Back to this page after a lost reply returns the same participant, never a second.
'use strict';

// 22 base64url characters of fresh randomness (128 bits).
function randomId() {
  const bytes = crypto.getRandomValues(new Uint8Array(16));
  return btoa(String.fromCharCode(...bytes)).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

(async () => {
  const study = decodeURIComponent(location.pathname.split('/')[2] || '');
  const query = new URLSearchParams(location.search);
  const body = {};
  const ids = {
    PROLIFIC_PID: 'prolific_pid', STUDY_ID: 'study_id', SESSION_ID: 'session_id',
    workerId: 'mturk_worker_id', assignmentId: 'mturk_assignment_id',
  };
  for (const [param, field] of Object.entries(ids)) {
    if (query.get(param)) body[field] = query.get(param);
  }
  const key = 'scalestudy.registration.' + study;
  let requestId = null;
  try {
    requestId = sessionStorage.getItem(key);
    if (!requestId) {
      requestId = randomId();
      sessionStorage.setItem(key, requestId);
    }
  } catch (error) {
    requestId = randomId();  // storage blocked: still safe to retry within this page
  }
  body.client_request_id = requestId;
  const app = document.getElementById('app');
  // Retried with the same body while the server is unreachable (api.js).
  const reply = await Api.request('POST', '/api/studies/' + encodeURIComponent(study) + '/participants', body);
  if (reply.status === 200 || reply.status === 201) {
    location.replace(reply.body.url);
    return;
  }
  const message = reply.body && reply.body.error ? reply.body.error.message
    : 'The study could not be started. Please try again later.';
  app.replaceChildren();
  const p = document.createElement('p');
  p.className = 'error';
  p.textContent = message;
  app.append(p);
})();

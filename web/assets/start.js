// The participant link /s/{study}: registers the participant (with Prolific's ids from the query
// string, so a returning participant resumes) and moves to their own page /p/{token}.
'use strict';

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
  const app = document.getElementById('app');
  const response = await fetch('/api/studies/' + encodeURIComponent(study) + '/participants', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  }).catch(() => null);
  if (response && (response.status === 200 || response.status === 201)) {
    const created = await response.json();
    location.replace(created.url);
    return;
  }
  let message = 'The study could not be started. Please try again later.';
  if (response) {
    const error = await response.json().catch(() => null);
    if (error && error.error) message = error.error.message;
  }
  app.replaceChildren();
  const p = document.createElement('p');
  p.className = 'error';
  p.textContent = message;
  app.append(p);
})();

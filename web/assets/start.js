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
  // The study's preview link (/s/<study>?preview=<key>): a preview participant, apart from any
  // real registration of this tab.
  if (query.get('preview')) body.preview = query.get('preview');
  const key = 'scalestudy.registration.' + study + (body.preview ? '.preview' : '');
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
  // The study's language first: every word below is in it.
  const info = await Api.request('GET', '/api/studies/' + encodeURIComponent(study));
  await I18n.load(info.status === 200 ? info.body.language : I18n.browserLanguage(),
    info.status === 200 ? info.body.dir : 'ltr');
  const t = I18n.t;
  const app = document.getElementById('app');
  const show = (text, className) => {
    const p = document.createElement('p');
    if (className) p.className = className;
    p.textContent = text;
    app.replaceChildren(p);
  };
  // Retried with the same body while the server is unreachable (api.js), and after the wait a
  // 429 asks for (many participants starting from one network, e.g. a lab).
  let reply;
  for (;;) {
    reply = await Api.request('POST', '/api/studies/' + encodeURIComponent(study) + '/participants', body);
    if (reply.status !== 429) break;
    const wait = Math.min(60, Math.max(1, reply.retryAfter || 5));
    show(t('start.busy', { seconds: wait }));
    await new Promise((resolve) => setTimeout(resolve, wait * 1000));
  }
  if (reply.status === 200 || reply.status === 201) {
    location.replace(reply.body.url);
    return;
  }
  // The server's own words in English; the catalog's for what a participant can meet.
  const field = reply.body && reply.body.error ? reply.body.error.field : '';
  const known = { 403: 'start.closed', 409: 'start.full' }[reply.status];
  show(known && field === 'study' ? t(known)
    : (I18n.language === 'en' && reply.body && reply.body.error ? reply.body.error.message
      : t(reply.status === 404 ? 'error.invalid_link' : 'start.failed')), 'error');
})();

// The participant page /p/{token}: shows the current step from the API and sends its answer.
// The server decides what comes next; a reload always returns to the current step.
'use strict';

// SIGN CONVENTION (learner/include/learner/feedback_model.h): a positive value prefers A, the
// first video (left, or top on a phone). The slider runs from A on the left to B on the right, so
// the value sent is the negated slider position. This is the only place the page maps positions
// to values.
const sliderToValue = (position) => -position;
const valueToSlider = (value) => -value;
const SOFT_CHOICES = [
  { label: 'a', value: 1 },        // "A": prefers video A
  { label: 'neutral', value: 0 },  // "About equal"
  { label: 'b', value: -1 },       // "B": prefers video B
];

const token = location.pathname.split('/')[2] || '';
const app = document.getElementById('app');
const t = (key, values) => I18n.t(key, values);

// Where the videos are: side by side, or A above B on a narrow screen (style.css, same width).
// A comes first in reading order: on the left, or on the right of a right-to-left page. Protocol
// texts name them with {A} and {B}; the page writes the position the participant sees.
const stacked = window.matchMedia('(max-width: 700px)');
const placeWords = () => {
  if (stacked.matches) return { A: t('place.top', { side: 'A' }), B: t('place.bottom', { side: 'B' }) };
  const [first, second] = I18n.rtl ? ['place.right', 'place.left'] : ['place.left', 'place.right'];
  return { A: t(first, { side: 'A' }), B: t(second, { side: 'B' }) };
};
const place = (text) => String(text).replace(/\{([AB])\}/g, (_, side) => placeWords()[side]);
// An element showing protocol text; it is written again when the layout changes.
function placed(tag, attributes, template) {
  const node = el(tag, Object.assign({ 'data-template': template }, attributes));
  node.textContent = place(template);
  return node;
}
stacked.addEventListener('change', () => {
  for (const node of app.querySelectorAll('[data-template]')) node.textContent = place(node.dataset.template);
  fitVideos();
});

function el(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (key === 'text') node.textContent = value;
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else if (value !== false && value !== undefined) node.setAttribute(key, value === true ? '' : value);
  }
  node.append(...children.filter((c) => c !== null && c !== undefined));
  return node;
}

// A practice question (query.practice) is shown before its block and is not one of its questions.
const isQuestion = (step) => step.kind === 'query' && !step.query.practice;

function progress(step) {
  const values = { n: step.index + 1, total: step.total };
  if (isQuestion(step)) Object.assign(values, { q: step.query.index + 1, count: step.query.count });
  return el('p', { class: 'progress', text: t(isQuestion(step) ? 'progress.step_question' : 'progress.step', values) });
}

function titleOf(step) {
  const what = step.kind === 'query'
    ? (step.query.practice ? place(step.query.practice.title)
      : t('title.question', { q: step.query.index + 1, count: step.query.count }))
    : t('title.' + step.kind);
  return step.study && step.study.title ? what + ' - ' + step.study.title : what;
}

async function load() {
  const reply = await Api.request('GET', '/api/participants/' + encodeURIComponent(token) + '/step');
  const study = reply.status === 200 && reply.body.study ? reply.body.study : null;
  await I18n.load(study ? study.language : I18n.browserLanguage(), study ? study.dir : undefined);
  if (reply.status !== 200) return showError(reply);
  ClientEvents.start(token);  // a known link only: an unknown one's events would count as guesses
  show(reply.body, null, true);
  // A reload, or Back/Forward to this page: on the step it showed again.
  const navigation = performance.getEntriesByType('navigation')[0];
  if (navigation && navigation.type !== 'navigate') ClientEvents.record('reload', { navigation: navigation.type });
}

// The server's messages are English: shown as they are on an English page, else the catalog's
// general words.
function errorText(reply, fallback) {
  return I18n.language === 'en' && reply.body && reply.body.error ? reply.body.error.message : t(fallback);
}

function showError(reply) {
  const message = reply.status === 404 ? t('error.invalid_link') : errorText(reply, 'error.generic');
  app.replaceChildren(el('h1', { text: t('error.title') }), el('p', { class: 'error', text: message }));
}

// Gives the shown step's answer controls back after a refused answer, as the step's own rules
// have them (a query's gate: exposure, videos started, watched); null: enable the clicked button.
let restoreControls = null;

async function submit(step, response, meta, button) {
  if (button) button.disabled = true;
  ClientEvents.flush();
  const body = { response };
  if (meta) body.meta = meta;
  const reply = await Api.request(
    'POST', '/api/participants/' + encodeURIComponent(token) + '/steps/' + encodeURIComponent(step.id), body);
  if (reply.status === 200 && reply.body.practice) return showPracticeFeedback(step, reply.body);
  if (reply.status === 200) return show(reply.body.next, reply.body);
  if (reply.status === 409 && reply.body.current) return show(reply.body.current);
  if (restoreControls) restoreControls();
  else if (button) button.disabled = false;
  const error = errorText(reply, 'error.check_answer');
  const note = app.querySelector('.form-error');
  if (note) note.textContent = error;
  else showError(reply);
}

// When the step shown now replaced the one before. The second click of a double click that
// answered that one lands here: it selects no words of this step (nor focuses a control).
let stepShownAt = 0;
document.addEventListener('mousedown', (event) => {
  if (event.detail > 1 && performance.now() - stepShownAt < 1000) event.preventDefault();
});

// Shows `step`; `reply` is the answer's reply that led here (a quiz's "correct"); `loaded`: the
// page was (re)loaded to show it, not reached by answering.
function show(step, reply, loaded = false) {
  stepShownAt = performance.now();
  window.scrollTo(0, 0);
  const render = {
    consent: showConsent, instructions: showInstructions, quiz: showQuiz, form: showForm,
    survey: showForm, query: showQuery, rating: showRating, complete: showComplete,
  }[step.kind];
  ClientEvents.onStep(step.id);
  document.title = titleOf(step);
  const top = el('div', { class: 'topline' }, progress(step));
  // Withdrawing is for participants: offered once they consented, until they completed.
  if (step.withdrawal && step.kind !== 'consent' && step.kind !== 'complete') top.append(withdrawControl(step));
  // The step shown until now stops loading its videos: on a slow link they would take the next
  // step's bandwidth (a removed element keeps loading until it is collected).
  for (const video of app.querySelectorAll('video')) {
    video.removeAttribute('src');
    video.load();
  }
  app.replaceChildren(top);
  app.dataset.kind = step.kind;  // what is shown, for tests and styling
  app.dataset.step = step.id;
  restoreControls = null;
  render(step, reply, loaded);
  const focus = app.querySelector('h1');
  if (focus) { focus.tabIndex = -1; focus.focus(); }
  fitVideos();
}

// "Withdraw and delete my data", when the protocol allows it: after a confirmation every row of
// this participant is deleted on the server.
function withdrawControl(step) {
  const button = el('button', { class: 'withdraw', text: t('withdraw.button') });
  button.addEventListener('click', async () => {
    if (!window.confirm(t('withdraw.confirm'))) return;
    button.disabled = true;
    const reply = await Api.request('POST', '/api/participants/' + encodeURIComponent(token) + '/withdraw', { confirm: true });
    if (reply.status === 200) {
      app.dataset.kind = 'withdrawn';
      document.title = titleOf({ kind: 'withdrawn', study: step.study });
      app.replaceChildren(el('h1', { text: t('withdraw.done_title') }),
        el('p', { text: t('withdraw.done_text') }));
    } else {
      button.disabled = false;
      showError(reply);
    }
  });
  return button;
}

function showConsent(step) {
  const agree = el('button', { class: 'primary', text: t('consent.agree'),
    onclick: () => submit(step, { consent: true }, null, agree) });
  const decline = el('button', { text: t('consent.decline'),
    onclick: () => submit(step, { consent: false }, null, decline) });
  app.append(el('h1', { text: t('consent.heading') }), placed('p', { class: 'text' }, step.consent.text),
    el('div', { class: 'actions' }, decline, agree), el('p', { class: 'form-error', role: 'alert' }));
}

// After a practice question's answer (stored: a reload shows the next step): the protocol's words
// for that answer, then Continue to the block's first question.
function showPracticeFeedback(step, reply) {
  for (const video of app.querySelectorAll('video')) {
    video.removeAttribute('src');
    video.load();
  }
  const next = el('button', { class: 'primary', id: 'continue', text: t('common.continue'),
    onclick: () => show(reply.next, reply) });
  app.replaceChildren(el('div', { class: 'topline' }, progress(step)),
    placed('h1', {}, step.query.practice.title),
    placed('p', { class: 'text practice-feedback', role: 'status' }, reply.practice.feedback),
    el('div', { class: 'actions' }, next));
  app.dataset.kind = 'practice_feedback';
  const heading = app.querySelector('h1');
  heading.tabIndex = -1;
  heading.focus();
}

function showInstructions(step) {
  const next = el('button', { class: 'primary', text: t('common.continue'),
    onclick: () => submit(step, {}, null, next) });
  app.append(el('h1', { text: t('instructions.heading') }), placed('p', { class: 'text' }, step.instructions.text),
    el('div', { class: 'actions' }, next));
}

// This tab's last quiz attempt per step, {attempt, answers}: in sessionStorage, so that a reload
// keeps it (in this page's memory when storage is refused).
const quizAttempts = {};
const quizKey = (stepId) => 'scalestudy:quiz:' + token + ':' + stepId;
function rememberQuizAttempt(stepId, attempt) {
  quizAttempts[stepId] = attempt;
  try { sessionStorage.setItem(quizKey(stepId), JSON.stringify(attempt)); } catch (error) { /* memory only */ }
}
function lastQuizAttempt(stepId) {
  try {
    const stored = JSON.parse(sessionStorage.getItem(quizKey(stepId)) || 'null');
    if (stored) return stored;
  } catch (error) { /* memory only */ }
  return quizAttempts[stepId] || null;
}

// A wrong answer marks its question, says why in one line (the protocol's explanation) and
// offers the instructions to read again; the answers that were right stay chosen, so the
// participant only answers the wrong ones again.
function showQuiz(step, reply) {
  const form = el('form', { class: 'fields' });
  const incorrect = new Set(step.quiz.incorrect || []);
  const explanations = step.quiz.explanations || {};
  const last = lastQuizAttempt(step.id);
  const kept = last && last.attempt === step.quiz.attempts ? last.answers : {};
  for (const q of step.quiz.questions) {
    const wrong = incorrect.has(q.id);
    const set = el('fieldset', { class: wrong ? 'wrong' : '', 'aria-invalid': wrong ? 'true' : false },
      placed('legend', {}, q.question));
    if (wrong) {
      set.append(el('p', { class: 'why' }, el('strong', { text: t('quiz.not_correct') + ' ' }),
        placed('span', {}, explanations[q.id] || t('quiz.no_explanation'))));
    }
    q.options.forEach((option, i) => {
      set.append(el('label', { class: 'option' },
        el('input', { type: 'radio', name: q.id, value: String(i), required: true,
          checked: !wrong && kept[q.id] === i }), ' ', placed('span', {}, option)));
    });
    form.append(set);
  }
  const note = el('p', { class: 'form-error', role: 'alert',
    text: incorrect.size > 0 ? t('quiz.not_quite') : '' });  // after a reload too
  const send = el('button', { class: 'primary', type: 'submit', text: t('quiz.check') });
  form.append(note, el('div', { class: 'actions' }, send));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    const answers = {};
    for (const q of step.quiz.questions) answers[q.id] = Number(new FormData(form).get(q.id));
    rememberQuizAttempt(step.id, { attempt: step.quiz.attempts + 1, answers });
    submit(step, { attempt: step.quiz.attempts + 1, answers }, null, send);
  });
  app.append(el('h1', { text: t('quiz.heading') }));
  if (incorrect.size > 0 && step.quiz.instructions) {
    app.append(el('details', { class: 'reread', open: true },
      el('summary', { text: t('quiz.reread') }), placed('p', { class: 'text' }, step.quiz.instructions)));
  }
  app.append(form);
}

// A field's question, marked with * when an answer is required (the form says what * means); the
// control's own `required` (aria-required on a radio group) tells assistive technology.
function fieldLabel(tag, attributes, f) {
  return el(tag, attributes, placed('span', {}, f.label),
    f.required ? el('span', { class: 'required', 'aria-hidden': 'true', text: ' *' }) : null);
}

function showForm(step) {
  const fields = step[step.kind].fields;
  const form = el('form', { class: 'fields' });
  if (fields.some((f) => f.required)) {
    const [before, after] = t('form.required_note').split('{star}');
    form.append(el('p', { class: 'form-note' }, before,
      el('span', { class: 'required', text: '*' }), after === undefined ? '' : after));
  }
  for (const f of fields) {
    const id = 'field-' + f.id;
    let input;
    if (f.type === 'choice' || f.type === 'likert') {
      const options = f.type === 'choice' ? f.options : f.labels;
      input = el('fieldset', { class: f.type === 'choice' ? 'options-row' : 'likert', role: 'radiogroup',
        'aria-required': f.required ? 'true' : false }, fieldLabel('legend', {}, f));
      if (f.type === 'likert') input.style.setProperty('--points', options.length);
      options.forEach((option, i) => input.append(el('label', { class: 'option' },
        el('input', { type: 'radio', name: f.id, value: f.type === 'choice' ? option : String(i + 1),
          required: f.required }), ' ', placed('span', {}, option))));
      form.append(input);
      continue;
    }
    if (f.type === 'number') {
      input = el('input', { id, name: f.id, type: 'number', min: f.min, max: f.max, step: 'any', required: f.required });
    } else {
      input = el('textarea', { id, name: f.id, maxlength: f.max_length, rows: 3, required: f.required });
    }
    form.append(fieldLabel('label', { for: id, class: 'field-label' }, f), input);
  }
  const send = el('button', { class: 'primary', type: 'submit', text: t('common.continue') });
  form.append(el('p', { class: 'form-error', role: 'alert' }), el('div', { class: 'actions' }, send));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    const data = new FormData(form);
    const response = {};
    for (const f of fields) {
      const value = data.get(f.id);
      if (value === null || value === '') continue;
      response[f.id] = f.type === 'likert' || f.type === 'number' ? Number(value) : value;
    }
    submit(step, response, null, send);
  });
  app.append(el('h1', { text: t(step.kind === 'form' ? 'form.heading_preferences' : 'form.heading_survey') }), form);
}

const reducedMotion = window.matchMedia('(prefers-reduced-motion: reduce)');

// Two videos, A and B, started together; Sync restarts both from 0 in the same user gesture; a
// video that ended shows a Replay button (a click on the video replays it too). `counters`
// collects what the answer reports; `onChange` runs when a video starts playing, fails to load,
// or ends.
function videoPair(a, b, counters, onChange) {
  const make = (side, trajectory) => {
    const video = el('video', { src: trajectory.video, poster: trajectory.poster, muted: true,
      playsinline: true, preload: 'auto', 'aria-label': t('video.label', { side }) });
    video.muted = true;
    const replay = el('button', { class: 'replay', type: 'button', hidden: true, text: t('video.replay', { side }) });
    const again = () => {
      counters.replays += 1;
      ClientEvents.record('replay', { video: side });
      replay.hidden = true;
      video.currentTime = 0;
      video.play().catch(() => { tap.hidden = false; });
    };
    replay.addEventListener('click', again);
    video.addEventListener('click', again);
    video.addEventListener('play', () => { counters.plays[side] += 1; replay.hidden = true; });
    // Started: playing, or unable to play at all (then waiting for it would lock the page).
    video.addEventListener('playing', () => { counters.started[side] = true; onChange(); });
    video.addEventListener('error', () => {
      counters.started[side] = true;
      ClientEvents.record('video_error', { video: side, code: video.error ? video.error.code : null });
      onChange();
    });
    let stalls = 0;  // at most a few per video and question: a slow connection is one fact
    for (const event of ['stalled', 'waiting']) {
      video.addEventListener(event, () => {
        if (counters.started[side] && stalls++ < 5) ClientEvents.record('stall', { video: side, event });
      });
    }
    video.addEventListener('ended', () => { counters.ended[side] = true; replay.hidden = false; onChange(); });
    video.addEventListener('loadedmetadata', () => {
      // Its accessible name says what a screen reader cannot see: which one, how long, silent.
      if (Number.isFinite(video.duration)) {
        video.setAttribute('aria-label', t('video.described', { side, seconds: Math.round(video.duration) }));
      }
      fitVideos();
    });
    // The experimenter's text alternative, when the protocol gives one: read with the video.
    const description = trajectory.description
      ? el('p', { class: 'visually-hidden', id: 'description-' + side, text: trajectory.description }) : null;
    if (description) video.setAttribute('aria-describedby', description.id);
    return el('figure', { class: 'video', 'data-side': side }, video,
      el('span', { class: 'video-label', 'aria-hidden': 'true', text: side }), replay, description);
  };
  const first = make('A', a), second = make('B', b);
  const videos = [first.querySelector('video'), second.querySelector('video')];
  const playBoth = () => {
    for (const v of videos) {
      v.currentTime = 0;
      v.play().catch(() => {
        if (tap.hidden) ClientEvents.record('tap_to_play');
        tap.hidden = false;
        counters.tap_to_play = true;
      });
    }
  };
  const tap = el('button', { class: 'tap primary', type: 'button', hidden: true, text: t('video.tap'),
    onclick: () => { tap.hidden = true; playBoth(); } });
  const sync = el('button', { id: 'sync', class: 'secondary', type: 'button', text: t('video.sync'),
    title: t('video.sync_title'),
    onclick: () => { counters.syncs += 1; ClientEvents.record('sync'); playBoth(); } });
  // A participant who asks for reduced motion starts the pair themselves (the answer waits for
  // both to have started, as always).
  if (reducedMotion.matches) tap.hidden = false;
  else playBoth();
  return [el('div', { class: 'videos' }, first, second), el('div', { class: 'video-tools' }, tap, sync)];
}

// Scales the videos so that the whole question fits the window's height (the answer controls
// are never below the fold); on a wide screen they are limited by their column's width. Measured
// as the page is, without first letting the videos grow: a page taller than the window gets a
// scrollbar (on a desktop), its texts wrap to more lines, and what the videos leave would be
// overestimated; a page that changes height is fitted again (the ResizeObserver below).
function fitVideos() {
  const figures = [...app.querySelectorAll('figure.video')];
  if (figures.length === 0) return;
  const area = app.querySelector('.videos') || figures[0];  // the pair, or the rating's one video
  const columns = area === figures[0] ? 1 : getComputedStyle(area).gridTemplateColumns.split(' ').length;
  const rows = Math.ceil(figures.length / columns);
  const gap = parseFloat(getComputedStyle(area).rowGap) || 0;
  const around = app.getBoundingClientRect().height - area.getBoundingClientRect().height;
  const perVideo = (window.innerHeight - around - gap * (rows - 1)) / rows;
  const video = figures[0].querySelector('video');
  const aspect = video.videoWidth > 0 ? video.videoWidth / video.videoHeight : 16 / 9;
  const width = Math.max(160, Math.floor(perVideo * aspect));
  for (const f of figures) f.style.maxWidth = width + 'px';
}
window.addEventListener('resize', fitVideos);
// The rest of a question changes height as it goes on (the watch hint goes, a tap-to-play button
// comes): fit again, in the next frame rather than inside the observer's notification.
let refit = 0;
new ResizeObserver(() => {
  cancelAnimationFrame(refit);
  refit = requestAnimationFrame(fitVideos);
}).observe(app);

// Loads the videos the server says come next (a question whose pair does not depend on this
// answer), once the shown question's own can play through: before, they would share a slow link
// with them. The loading elements are kept until the next question's videos can play (the
// browser's media cache keeps what a live element loaded), then let go.
let warming = [];
function prefetch(urls) {
  const previous = warming;
  warming = [];
  const shown = [...app.querySelectorAll('.videos video')];
  whenEach(shown, 'canplay', HTMLMediaElement.HAVE_FUTURE_DATA, () => {
    for (const video of previous) {
      video.removeAttribute('src');
      video.load();
    }
  });
  whenEach(shown, 'canplaythrough', HTMLMediaElement.HAVE_ENOUGH_DATA, () => {
    for (const url of urls || []) {
      const video = document.createElement('video');
      video.preload = 'auto';
      video.muted = true;
      video.src = url;
      warming.push(video);
    }
  });
}

// Runs `then` once every video has reached `state` (or failed), `event` announcing it.
function whenEach(videos, event, state, then) {
  let waiting = videos.length;
  const one = () => { if (--waiting === 0) then(); };
  if (waiting === 0) then();
  for (const video of videos) {
    if (video.readyState >= state || video.error) {
      one();
      continue;
    }
    const reached = () => {
      video.removeEventListener(event, reached);
      video.removeEventListener('error', reached);
      one();
    };
    video.addEventListener(event, reached);
    video.addEventListener('error', reached);
  }
}

// Window blur/focus counts while a query is shown.
const attention = { blurs: 0, focuses: 0 };
window.addEventListener('blur', () => { attention.blurs += 1; });
window.addEventListener('focus', () => { attention.focuses += 1; });

function sliderText(value, labels) {
  if (Math.abs(value) < 1e-9) return labels.neutral;
  return t('slider.prefer', { side: value > 0 ? 'A' : 'B', amount: I18n.number(Math.abs(value)) });
}

// When this tab first showed the step, and how many times a page load showed it again (a
// reload, Back and Forward): the response time runs from the first display and survives reloads.
function displayRecord(stepId, loaded) {
  const key = 'scalestudy:shown:' + token + ':' + stepId;
  const now = Math.round(performance.timeOrigin + performance.now());
  let record = null;
  try { record = JSON.parse(sessionStorage.getItem(key) || 'null'); } catch (error) { record = null; }
  if (!record || typeof record.first !== 'number') record = { first: now, reloads: 0 };
  else if (loaded) record.reloads += 1;
  try { sessionStorage.setItem(key, JSON.stringify(record)); } catch (error) { /* this page only */ }
  return record;
}


function showQuery(step, reply, loaded) {
  const q = step.query;
  const shown = displayRecord(step.id, loaded);
  const counters = { replays: 0, syncs: 0, tap_to_play: false, plays: { A: 0, B: 0 },
    started: { A: false, B: false }, ended: { A: false, B: false } };
  attention.blurs = 0;
  attention.focuses = 0;
  const watched = () => !q.require_watched || (counters.ended.A && counters.ended.B);
  // The answer controls take no input until the question has been on screen for min_exposure_ms
  // and both videos have started: a double click on an answer cannot answer the next question.
  const exposureMs = q.feedback.min_exposure_ms ?? 1000;
  let exposed = exposureMs <= 0;
  const open = () => exposed && counters.started.A && counters.started.B;
  let update = () => {};
  const measurements = (extra) => Object.assign({
    rt_ms: Math.max(0, Math.round(performance.timeOrigin + performance.now() - shown.first)),
    reloads: shown.reloads, replays: counters.replays, syncs: counters.syncs,
    plays_a: counters.plays.A, plays_b: counters.plays.B, ended_a: counters.ended.A,
    ended_b: counters.ended.B, tap_to_play: counters.tap_to_play, blurs: attention.blurs,
    focuses: attention.focuses,
  }, extra);
  const scale = q.feedback.type === 'scale';
  if (q.practice) app.append(placed('p', { class: 'part-banner practice-banner' }, q.practice.title));
  if (q.index === 0) app.append(el('p', { class: 'part-banner', role: 'status', text: t('part.' + q.feedback.type) }));
  app.append(el('h1', { text: t(scale ? 'query.heading_scale' : 'query.heading_choice') }),
    ...videoPair(q.a, q.b, counters, () => update()));
  const gate = el('p', { class: 'hint', text: q.require_watched ? t('query.watch_first') : '' });
  if (scale) {
    const start = valueToSlider(q.feedback.start);
    // chosen: the participant answered with the slider (a pointer down on it, or a change of its
    // value; focus alone, e.g. Tab, is not an answer). moved: the value changed at least once.
    let chosen = false, moved = false;
    const slider = el('input', { type: 'range', id: 'slider', min: -1, max: 1, step: q.feedback.epsilon,
      value: start, disabled: true, 'aria-label': t('slider.label'),
      'aria-valuetext': t('slider.not_answered', { value: sliderText(sliderToValue(start), q.feedback.labels) }) });
    const value = el('output', { id: 'slider-value', for: 'slider', text: t('slider.move') });
    const send = el('button', { id: 'submit', class: 'primary', text: t('slider.submit'), disabled: true });
    update = () => {
      slider.disabled = !open();
      send.disabled = !(open() && chosen && watched());
      gate.hidden = watched();
    };
    const choose = () => {
      // Locked (min_exposure_ms, videos not started): a tap is not an answer. A disabled input
      // still gets pointer events in Chromium.
      if (slider.disabled) return;
      chosen = true;
      value.textContent = sliderText(sliderToValue(Number(slider.value)), q.feedback.labels);
      slider.setAttribute('aria-valuetext', value.textContent);  // what a screen reader says
      update();
    };
    slider.addEventListener('pointerdown', choose);  // a deliberate tap, also on the handle at 0
    slider.addEventListener('input', () => { moved = true; choose(); });
    send.addEventListener('click', () => {
      const level = Math.round(sliderToValue(Number(slider.value)) / q.feedback.epsilon) * q.feedback.epsilon;
      submit(step, { value: Number(level.toFixed(6)) }, measurements({ slider_start: q.feedback.start, moved }), send);
    });
    app.append(el('div', { class: 'slider' }, el('div', { class: 'slider-track' }, slider),
      el('div', { class: 'slider-labels' }, placed('span', {}, q.feedback.labels.a),
        placed('span', {}, q.feedback.labels.neutral), placed('span', {}, q.feedback.labels.b)),
      el('p', { class: 'slider-value' }, value)),
    gate, el('p', { class: 'form-error', role: 'alert' }), el('div', { class: 'actions' }, send));
  } else {
    const buttons = SOFT_CHOICES.map(({ label, value }) => {
      const button = el('button', { class: 'choice', 'data-value': String(value), disabled: true,
        text: place(q.feedback.labels[label]) });
      button.addEventListener('click', () => {
        for (const b of buttons) b.disabled = true;
        submit(step, { value }, measurements({}));
      });
      return button;
    });
    update = () => {
      for (const b of buttons) b.disabled = !(open() && watched());
      gate.hidden = watched();
    };
    app.append(el('div', { class: 'choices', role: 'group', 'aria-label': t('query.answer_group') }, ...buttons), gate,
      el('p', { class: 'form-error', role: 'alert' }));
  }
  update();
  restoreControls = () => update();
  if (!exposed) setTimeout(() => { exposed = true; update(); }, exposureMs);
  prefetch(step.prefetch);
}

function showRating(step) {
  const r = step.rating;
  const video = el('video', { src: r.trajectory.video, poster: r.trajectory.poster, muted: true,
    playsinline: true, preload: 'auto', controls: true, autoplay: !reducedMotion.matches });
  video.muted = true;
  const set = el('fieldset', { class: 'likert' }, placed('legend', {}, r.statement));
  set.style.setProperty('--points', r.labels.length);
  r.labels.forEach((label, i) => set.append(el('label', { class: 'option' },
    el('input', { type: 'radio', name: 'rating', value: String(i + 1), required: true }), ' ',
    el('span', { text: label }))));
  const send = el('button', { class: 'primary', type: 'submit', text: t('common.continue') });
  const form = el('form', {}, set, el('div', { class: 'actions' }, send));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    submit(step, { rating: Number(new FormData(form).get('rating')) }, null, send);
  });
  app.append(el('h1', { text: t('rating.heading') }),
    placed('p', { class: 'explanation' }, r.explanation || t('protocol.rating_explanation')),
    el('figure', { class: 'video single' }, video), form);
}

function showComplete(step) {
  const c = step.complete;
  if (c.timed_out) {
    app.append(el('h1', { text: t('complete.timed_out_title') }), el('p', { text: t('complete.timed_out_text') }));
    return;
  }
  if (c.declined) {
    app.append(el('h1', { text: t('complete.declined_title') }), el('p', { text: t('complete.declined_text') }));
    if (!c.code) return;
    app.append(el('p', { text: t('complete.declined_code') }), el('p', { class: 'code', text: c.code }));
  } else {
    app.append(el('h1', { text: t('complete.title') }), el('p', { text: t('complete.code') }),
      el('p', { class: 'code', text: c.code }));
  }
  if (c.redirect_url) {
    app.append(el('p', {}, el('a', { href: c.redirect_url, text: t('complete.return') })));
    setTimeout(() => location.assign(c.redirect_url), 3000);
  }
}

load();

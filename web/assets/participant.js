// The participant page /p/{token}: shows the current step from the API and sends its answer.
// The server decides what comes next; a reload always returns to the current step.
'use strict';

// SIGN CONVENTION (learner/include/learner/feedback_model.h): a positive value prefers A, the
// video on the LEFT. The slider runs from A on the left to B on the right, so the value sent is
// the negated slider position. This is the only place the page maps positions to values.
const sliderToValue = (position) => -position;
const valueToSlider = (value) => -value;
const SOFT_CHOICES = [
  { label: 'a', value: 1 },        // "A": prefers the left video
  { label: 'neutral', value: 0 },  // "About Equal"
  { label: 'b', value: -1 },       // "B": prefers the right video
];

const token = location.pathname.split('/')[2] || '';
const app = document.getElementById('app');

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

function progress(step) {
  let text = 'Step ' + (step.index + 1) + ' of ' + step.total;
  if (step.kind === 'query') {
    text += ' · question ' + (step.query.index + 1) + ' of ' + step.query.count;
  }
  return el('p', { class: 'progress', text });
}

async function load() {
  const reply = await Api.request('GET', '/api/participants/' + encodeURIComponent(token) + '/step');
  if (reply.status !== 200) return showError(reply);
  show(reply.body);
}

function showError(reply) {
  const message = reply.status === 404
    ? 'This study link is not valid. Please use the link you were given.'
    : (reply.body && reply.body.error ? reply.body.error.message : 'Something went wrong.');
  app.replaceChildren(el('h1', { text: 'Sorry' }), el('p', { class: 'error', text: message }));
}

async function submit(step, response, meta, button) {
  if (button) button.disabled = true;
  const body = { response };
  if (meta) body.meta = meta;
  const reply = await Api.request(
    'POST', '/api/participants/' + encodeURIComponent(token) + '/steps/' + encodeURIComponent(step.id), body);
  if (reply.status === 200) return show(reply.body.next, reply.body);
  if (reply.status === 409 && reply.body.current) return show(reply.body.current);
  if (button) button.disabled = false;
  for (const choice of app.querySelectorAll('button.choice')) choice.disabled = false;
  const error = reply.body && reply.body.error ? reply.body.error.message : 'Please check your answer.';
  const note = app.querySelector('.form-error');
  if (note) note.textContent = error;
  else showError(reply);
}

function show(step, reply) {
  window.scrollTo(0, 0);
  const render = {
    consent: showConsent, instructions: showInstructions, quiz: showQuiz, form: showForm,
    survey: showForm, query: showQuery, rating: showRating, complete: showComplete,
  }[step.kind];
  app.replaceChildren(progress(step));
  app.dataset.kind = step.kind;  // what is shown, for tests and styling
  app.dataset.step = step.id;
  render(step, reply);
  if (step.withdrawal && step.kind !== 'complete') app.append(withdrawControl());
  const focus = app.querySelector('h1');
  if (focus) { focus.tabIndex = -1; focus.focus(); }
}

// "Withdraw and delete my data", when the protocol allows it: after a confirmation every row of
// this participant is deleted on the server.
function withdrawControl() {
  const button = el('button', { class: 'withdraw', text: 'Withdraw and delete my data' });
  button.addEventListener('click', async () => {
    if (!window.confirm('Withdraw from the study and delete all your answers? This cannot be undone.')) return;
    button.disabled = true;
    const reply = await Api.request('POST', '/api/participants/' + encodeURIComponent(token) + '/withdraw', { confirm: true });
    if (reply.status === 200) {
      app.dataset.kind = 'withdrawn';
      app.replaceChildren(el('h1', { text: 'Your data has been deleted' }),
        el('p', { text: 'You have withdrawn from the study. You can close this page.' }));
    } else {
      button.disabled = false;
      showError(reply);
    }
  });
  return el('p', { class: 'withdraw-row' }, button);
}

function showConsent(step) {
  const agree = el('button', { class: 'primary', text: 'I agree',
    onclick: () => submit(step, { consent: true }, null, agree) });
  const decline = el('button', { text: 'I do not agree',
    onclick: () => submit(step, { consent: false }, null, decline) });
  app.append(el('h1', { text: 'Consent' }), el('p', { class: 'text', text: step.consent.text }),
    el('div', { class: 'actions' }, decline, agree), el('p', { class: 'form-error', role: 'alert' }));
}

function showInstructions(step) {
  const next = el('button', { class: 'primary', text: 'Continue',
    onclick: () => submit(step, {}, null, next) });
  app.append(el('h1', { text: 'Instructions' }), el('p', { class: 'text', text: step.instructions.text }),
    el('div', { class: 'actions' }, next));
}

function showQuiz(step, reply) {
  const form = el('form', { class: 'fields' });
  const incorrect = new Set(step.quiz.incorrect || []);
  for (const q of step.quiz.questions) {
    const set = el('fieldset', { class: incorrect.has(q.id) ? 'wrong' : '' }, el('legend', { text: q.question }));
    q.options.forEach((option, i) => {
      set.append(el('label', { class: 'option' },
        el('input', { type: 'radio', name: q.id, value: String(i), required: true }), ' ' + option));
    });
    form.append(set);
  }
  const note = el('p', { class: 'form-error', role: 'alert',
    text: reply && reply.correct === false ? 'Not quite: please look at the marked questions again.' : '' });
  const send = el('button', { class: 'primary', type: 'submit', text: 'Check answers' });
  form.append(note, el('div', { class: 'actions' }, send));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    const answers = {};
    for (const q of step.quiz.questions) answers[q.id] = Number(new FormData(form).get(q.id));
    submit(step, { attempt: step.quiz.attempts + 1, answers }, null, send);
  });
  app.append(el('h1', { text: 'A few questions about the instructions' }), form);
}

function showForm(step) {
  const fields = step[step.kind].fields;
  const form = el('form', { class: 'fields' });
  for (const f of fields) {
    const id = 'field-' + f.id;
    let input;
    if (f.type === 'choice' || f.type === 'likert') {
      input = el('fieldset', {}, el('legend', { text: f.label }));
      const options = f.type === 'choice' ? f.options : f.labels;
      options.forEach((option, i) => input.append(el('label', { class: 'option' },
        el('input', { type: 'radio', name: f.id, value: f.type === 'choice' ? option : String(i + 1),
          required: f.required }), ' ' + option)));
      form.append(input);
      continue;
    }
    if (f.type === 'number') {
      input = el('input', { id, name: f.id, type: 'number', min: f.min, max: f.max, step: 'any', required: f.required });
    } else {
      input = el('textarea', { id, name: f.id, maxlength: f.max_length, rows: 3, required: f.required });
    }
    form.append(el('label', { for: id, class: 'field-label', text: f.label }), input);
  }
  const send = el('button', { class: 'primary', type: 'submit', text: 'Continue' });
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
  app.append(el('h1', { text: step.kind === 'form' ? 'Your preferences' : 'About the questions' }), form);
}

// Two videos side by side, started together; Sync restarts both from 0 in the same user gesture;
// a click on one video replays that one. `counters` collects what the answer reports;
// `onChange` runs when a video starts playing, fails to load, or ends.
function videoPair(a, b, counters, onChange) {
  const make = (side, trajectory) => {
    const video = el('video', { src: trajectory.video, poster: trajectory.poster, muted: true,
      playsinline: true, preload: 'auto', 'aria-label': 'Video ' + side + ' (click to replay)' });
    video.muted = true;
    video.addEventListener('play', () => { counters.plays[side] += 1; });
    // Started: playing, or unable to play at all (then waiting for it would lock the page).
    for (const event of ['playing', 'error']) {
      video.addEventListener(event, () => { counters.started[side] = true; onChange(); });
    }
    video.addEventListener('ended', () => { counters.ended[side] = true; onChange(); });
    video.addEventListener('click', () => {
      counters.replays += 1;
      video.currentTime = 0;
      video.play().catch(() => { tap.hidden = false; });
    });
    return el('figure', { class: 'video' }, video, el('figcaption', { text: side }));
  };
  const left = make('A', a), right = make('B', b);
  const videos = [left.querySelector('video'), right.querySelector('video')];
  const playBoth = () => {
    for (const v of videos) {
      v.currentTime = 0;
      v.play().catch(() => { tap.hidden = false; counters.tap_to_play = true; });
    }
  };
  const tap = el('button', { class: 'tap', hidden: true, text: 'Tap to play',
    onclick: () => { tap.hidden = true; playBoth(); } });
  const sync = el('button', { id: 'sync', text: 'Sync Videos',
    onclick: () => { counters.syncs += 1; playBoth(); } });
  playBoth();
  return el('div', {}, el('div', { class: 'videos' }, left, right), el('div', { class: 'actions' }, tap, sync));
}

// Warms the browser's cache with videos the server says come next (validation queries are fixed).
function prefetch(urls) {
  for (const url of urls || []) {
    const video = document.createElement('video');
    video.preload = 'auto';
    video.muted = true;
    video.src = url;
  }
}

// Window blur/focus counts while a query is shown.
const attention = { blurs: 0, focuses: 0 };
window.addEventListener('blur', () => { attention.blurs += 1; });
window.addEventListener('focus', () => { attention.focuses += 1; });

function sliderText(value, labels) {
  if (Math.abs(value) < 1e-9) return labels.neutral;
  return (value > 0 ? 'Prefer A' : 'Prefer B') + ' (' + Math.abs(value).toFixed(2).replace(/0$/, '') + ')';
}

function showQuery(step) {
  const q = step.query;
  const onset = performance.now();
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
    rt_ms: Math.round(performance.now() - onset), replays: counters.replays, syncs: counters.syncs,
    plays_a: counters.plays.A, plays_b: counters.plays.B, ended_a: counters.ended.A,
    ended_b: counters.ended.B, tap_to_play: counters.tap_to_play, blurs: attention.blurs,
    focuses: attention.focuses,
  }, extra);
  app.append(el('h1', { text: q.feedback.type === 'scale' ? 'Which video do you prefer, and how much?' : 'Which video do you prefer?' }),
    videoPair(q.a, q.b, counters, () => update()));
  const gate = el('p', { class: 'hint', text: q.require_watched ? 'Please watch both videos to the end first.' : '' });
  if (q.feedback.type === 'scale') {
    const start = valueToSlider(q.feedback.start);
    // chosen: the participant answered with the slider (a pointer down on it, or a change of its
    // value; focus alone, e.g. Tab, is not an answer). moved: the value changed at least once.
    let chosen = false, moved = false;
    const slider = el('input', { type: 'range', id: 'slider', min: -1, max: 1, step: q.feedback.epsilon,
      value: start, disabled: true, 'aria-label': 'Preference between A (left) and B (right)' });
    const shown = el('output', { id: 'slider-value', for: 'slider', text: 'Move the slider' });
    const send = el('button', { id: 'submit', class: 'primary', text: 'Submit', disabled: true });
    update = () => {
      slider.disabled = !open();
      send.disabled = !(open() && chosen && watched());
      gate.hidden = watched();
    };
    const choose = () => {
      chosen = true;
      shown.textContent = sliderText(sliderToValue(Number(slider.value)), q.feedback.labels);
      update();
    };
    slider.addEventListener('pointerdown', choose);  // a deliberate tap, also on the handle at 0
    slider.addEventListener('input', () => { moved = true; choose(); });
    send.addEventListener('click', () => {
      const value = Math.round(sliderToValue(Number(slider.value)) / q.feedback.epsilon) * q.feedback.epsilon;
      submit(step, { value: Number(value.toFixed(6)) }, measurements({ slider_start: q.feedback.start, moved }), send);
    });
    app.append(el('div', { class: 'slider' }, slider,
      el('div', { class: 'slider-labels' }, el('span', { text: q.feedback.labels.a }),
        el('span', { text: q.feedback.labels.neutral }), el('span', { text: q.feedback.labels.b })),
      el('p', { class: 'slider-value' }, shown)),
    gate, el('p', { class: 'form-error', role: 'alert' }), el('div', { class: 'actions' }, send));
  } else {
    const buttons = SOFT_CHOICES.map(({ label, value }) => {
      const button = el('button', { class: 'choice', 'data-value': String(value), disabled: true,
        text: q.feedback.labels[label] });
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
    app.append(el('div', { class: 'actions choices' }, ...buttons), gate, el('p', { class: 'form-error', role: 'alert' }));
  }
  update();
  if (!exposed) setTimeout(() => { exposed = true; update(); }, exposureMs);
  prefetch(step.prefetch);
}

function showRating(step) {
  const r = step.rating;
  const video = el('video', { src: r.trajectory.video, poster: r.trajectory.poster, muted: true,
    playsinline: true, preload: 'auto', controls: true, autoplay: true });
  video.muted = true;
  const set = el('fieldset', { class: 'likert' }, el('legend', { text: r.statement }));
  r.labels.forEach((label, i) => set.append(el('label', { class: 'option' },
    el('input', { type: 'radio', name: 'rating', value: String(i + 1), required: true }), ' ' + label)));
  const send = el('button', { class: 'primary', type: 'submit', text: 'Continue' });
  const form = el('form', {}, set, el('div', { class: 'actions' }, send));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    submit(step, { rating: Number(new FormData(form).get('rating')) }, null, send);
  });
  app.append(el('h1', { text: 'What the robot learned' }), el('figure', { class: 'video single' }, video), form);
}

function showComplete(step) {
  const c = step.complete;
  if (c.declined) {
    app.append(el('h1', { text: 'Thank you' }), el('p', { text: 'You did not agree to take part. You can close this page.' }));
    return;
  }
  app.append(el('h1', { text: 'Thank you!' }), el('p', { text: 'Your answers are saved. Your completion code is:' }),
    el('p', { class: 'code', text: c.code }));
  if (c.redirect_url) {
    app.append(el('p', {}, el('a', { href: c.redirect_url, text: 'Return to the recruitment site' })));
    setTimeout(() => location.assign(c.redirect_url), 3000);
  }
}

load();

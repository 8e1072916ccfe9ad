// The experimenters' dashboard (/admin, behind the admin cookie): counts by status, open/close,
// the study-wide measures per condition (validation log-likelihood and ratings, like the paper's
// figure 5), every participant's progress, one participant's answers and posterior, and the data
// downloads. Polls the admin API every few seconds.
'use strict';

const POLL_MS = 5000;
// The analysis' measure ids in the report's words (analysis_report.cc); a post-survey field keeps
// its id.
const MEASURE_NAMES = { log_likelihood: 'Validation log-likelihood', rating: 'Rating of the learned optimum' };
const STATUS_NAMES = { started: 'started', in_progress: 'in progress', completed: 'completed',
  returned: 'returned (no consent)', timed_out: 'timed out', withdrawn: 'withdrawn',
  deleted_by_admin: 'deleted by you' };

const app = document.getElementById('app');
let base = '';
let selected = null;  // the participant whose details are shown
let role = 'owner';  // the experimenter's role in the study shown (owner, analyst, viewer)

function el(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (key === 'text') node.textContent = value;
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else if (value === true) node.setAttribute(key, '');
    else if (value !== false) node.setAttribute(key, value);
  }
  node.append(...children.filter((child) => child !== null && child !== undefined));
  return node;
}

async function getJson(path) {
  const response = await fetch(path, { cache: 'no-store' });
  if (response.status === 401) { location.assign('/admin'); throw new Error('logged out'); }
  if (!response.ok) throw new Error(path + ': HTTP ' + response.status);
  return response.json();
}

// "12 min 5 s", "1 h 3 min"; "—" for none.
function duration(seconds) {
  if (seconds === null || seconds === undefined) return '—';
  const s = Math.round(seconds);
  if (s < 60) return s + ' s';
  if (s < 3600) return Math.floor(s / 60) + ' min ' + (s % 60) + ' s';
  return Math.floor(s / 3600) + ' h ' + Math.floor((s % 3600) / 60) + ' min';
}

function ago(seconds) {
  if (seconds < 60) return seconds + ' s ago';
  if (seconds < 3600) return Math.floor(seconds / 60) + ' min ago';
  if (seconds < 86400) return Math.floor(seconds / 3600) + ' h ago';
  return Math.floor(seconds / 86400) + ' d ago';
}

// The message of an error reply of the API ({"error": {"message"}}), or its status.
async function errorOf(reply) {
  const body = await reply.json().catch(() => null);
  return body && body.error ? body.error.message : 'status ' + reply.status;
}

function section(id, title) {
  return el('section', { id, class: 'admin-section' }, el('h2', { text: title }));
}

// The studies this server serves, to switch between when there are several: the choice is the
// page's address (/admin?study=ID), so a reload or a bookmark keeps it.
function switcher(studies, study) {
  if (studies.length < 2) return null;
  const choose = el('select', { id: 'study-switcher', onchange: () => {
    location.search = '?study=' + encodeURIComponent(choose.value);
  } }, ...studies.map((s) => el('option', { value: s.id,
    text: s.title + ' (' + s.id + (s.open ? '' : ', closed') + ')', selected: s.id === study.id })));
  return el('label', { class: 'study-switcher' }, 'Study ', choose);
}

// A superuser's action on a server of a studies folder: reread it (new, changed, removed files).
function rereadButton(me) {
  if (!me || !me.can_reread_studies) return null;
  const button = el('button', { id: 'reread-studies', type: 'button', text: 'Reread the studies folder',
    onclick: async () => {
      button.disabled = true;
      const reply = await fetch('/api/admin/reload', { method: 'POST' });
      if (!reply.ok) { alert('The folder could not be reread: ' + await errorOf(reply)); button.disabled = false; return; }
      const report = await reply.json();
      const lines = ['added', 'reloaded', 'closed'].filter((k) => report[k].length)
        .map((k) => k + ': ' + report[k].join(', '));
      for (const refused of report.refused) lines.push('refused ' + refused.file + ': ' + refused.reason);
      alert(lines.length ? lines.join('\n') : 'Nothing changed in the studies folder.');
      location.reload();
    } });
  return button;
}

function layout(study, studies, me) {
  base = '/api/admin/studies/' + encodeURIComponent(study.id);
  const logout = el('form', { method: 'post', action: '/admin/logout', class: 'inline' },
    el('button', { type: 'submit', text: 'Log out' }));
  const downloads = el('ul', {}, el('li', {}, el('a', { href: base + '/export.json', text: 'Everything (JSON)' })),
    ...study.export_tables.map((t) => el('li', {}, el('a', { href: base + '/export/' + t + '.csv', text: t + '.csv' }),
      ' (', el('a', { href: base + '/export/' + t + '.csv?bom=1', text: 'for Excel' }), ')')),
    el('li', {}, el('a', { href: base + '/prolific_approvals.csv', text: 'prolific_approvals.csv' }),
      ": the completed, not excluded participants' Prolific ids, for Prolific's bulk approval"),
    el('li', {}, el('a', { href: base + '/export/codebook.md', text: 'codebook.md' }),
      ': every column of every file, explained; ',
      el('a', { href: base + '/export/dataset_description.json', text: 'dataset_description.json' }),
      ' (the same, machine-readable: Psych-DS)'));
  role = study.role || 'owner';
  const data = section('data', 'Data');
  if (role === 'viewer') {
    data.append(el('p', { class: 'hint-left', text: 'Viewers see the dashboard without identifying ' +
      'columns; the downloads are for the study\'s analysts and owners.' }));
  } else {
    data.append(downloads, el('p', { class: 'hint-left', text: 'For the paper\'s analysis with ' +
      't-tests and an HTML report, run scalestudy analyze on the database.' }));
  }
  app.replaceChildren(
    el('header', { class: 'admin-header' }, el('h1', { text: study.title }),
      switcher(studies, study), rereadButton(me), el('span', { id: 'updated', class: 'progress' }), logout),
    el('div', { id: 'study-state' }),
    section('overview', 'Study-wide (completed participants, mean ± s.e.)'),
    section('participants', 'Participants'),
    el('section', { id: 'participant-detail', class: 'admin-section', hidden: true }),
    data, role === 'owner' ? section('audit', 'Audit log of this study') : null);
  app.setAttribute('data-dashboard', 'ready');
}

function showState(study, counts) {
  // Closing turns participants away: an outlined button that asks first, not the page's primary one.
  const toggle = el('button', { class: study.open ? 'danger' : 'primary', id: 'open-close',
    text: study.open ? 'Close the study' : 'Open the study',
    onclick: async () => {
      if (study.open && !confirm('Close the study? New participants will be turned away; ' +
        'those already taking part can finish. You can open it again.')) return;
      toggle.disabled = true;
      const reply = await fetch(base + (study.open ? '/close' : '/open'), { method: 'POST' });
      if (!reply.ok) alert('The study could not be ' + (study.open ? 'closed' : 'opened') + ': ' + await errorOf(reply));
      refresh();
    } });
  if (role !== 'owner') toggle.hidden = true;  // opening and closing are the owners'
  const chips = Object.keys(STATUS_NAMES).map((s) =>
    el('span', { class: 'chip status-' + s, 'data-status': s, text: STATUS_NAMES[s] + ': ' + (counts[s] || 0) }));
  // The preview link: the whole study, marked as a preview, without a slot or a place in the counts.
  const removePreviews = el('button', { class: 'danger', id: 'delete-previews', type: 'button',
    text: 'Delete the previews', hidden: role !== 'owner' || !study.previews,
    onclick: async () => {
      if (!confirm('Delete every preview participant of this study?')) return;
      const reply = await fetch(base + '/previews', { method: 'DELETE' });
      if (!reply.ok) alert('The previews could not be deleted: ' + await errorOf(reply));
      refresh();
    } });
  const preview = el('p', { id: 'preview' }, 'Preview link (no slot, left out of the counts and the analysis): ',
    el('a', { href: study.preview_link, target: '_blank', rel: 'noopener', text: location.origin + study.preview_link }),
    ' · ' + (study.previews || 0) + ' previews ', removePreviews);
  // Protocol versions: each participant is served by the one they registered under.
  const versions = study.protocol_versions || [];
  const version = el('p', { id: 'protocol-version' }, 'Protocol version ' + study.protocol_version +
    (versions.length > 1 ? ' (' + versions.map((v) => 'version ' + v.version + ': ' + v.participants +
      ' participants').join(', ') + '; each participant keeps theirs)' : ''));
  document.getElementById('study-state').replaceChildren(version, preview,
    el('p', { id: 'counts' }, el('strong', { text: counts.total + ' participants' }), ' · ' +
      study.answers + ' answers · the study is ' + (study.open ? 'open' : 'closed') + ' ', toggle),
    el('p', { class: 'chips' }, ...chips));
}

function showOverview(summary) {
  const charts = el('div', { class: 'charts' });
  const conditions = summary.conditions;
  const bar = (c, m) => ({ label: c.label, value: m.mean, error: m.se, n: m.n });
  charts.append(
    el('figure', { 'data-chart': 'log-likelihood' }, barChart(conditions.map((c) => bar(c, c.validation_log_likelihood)),
      { title: 'Validation log-likelihood', yLabel: 'log P(D_val | D)' })),
    el('figure', { 'data-chart': 'rating' }, barChart(conditions.map((c) => bar(c, c.rating)),
      { title: 'Rating of the learned optimum', yLabel: 'Likert (1-5)', min: 0, max: 5 })));
  if (summary.survey.length > 0) {
    charts.append(el('figure', { 'data-chart': 'survey' }, barChart(summary.survey.map((s) =>
      ({ label: s.field, value: s.value.mean, error: s.value.se, n: s.value.n })),
    { title: 'Post-survey', yLabel: 'rating', min: 0, max: 5 })));
  }
  const g = (c) => c.hedges_g.g === null ? '—'
    : `${formatNumber(c.hedges_g.g)} [${formatNumber(c.hedges_g.ci95[0])}, ${formatNumber(c.hedges_g.ci95[1])}]`;
  const tests = el('table', { class: 'data' }, el('tr', {}, ...['Measure', 'A', 'B', 'Test', 'n',
    'mean(A - B)', 't', 'p', "Hedges' g [95% CI]"].map((h) => el('th', { text: h }))),
  ...summary.comparisons.map((c) => el('tr', { title: c.reason }, ...[MEASURE_NAMES[c.measure] || c.measure, c.a, c.b, c.test,
    c.design === 'within' ? c.n : `${c.n_a} + ${c.n_b}`, formatNumber(c.mean_difference),
    c.t === null ? '∞' : formatNumber(c.t), c.p < 0.001 ? '< .001' : formatNumber(c.p), g(c)]
    .map((v) => el('td', { text: String(v) })))));
  const planned = (summary.planned || []).length === 0 ? [] : [el('h3', { text: 'Planned comparisons' }),
    el('table', { class: 'data', id: 'planned-table' }, el('tr', {}, ...['Id', 'Hypothesis', 'Direction', 'p',
      'p adjusted', 'Result'].map((h) => el('th', { text: h }))),
    ...summary.planned.map((r) => el('tr', {}, ...[r.id, r.hypothesis, r.sided,
      r.p === null ? '—' : formatNumber(r.p), r.p_adjusted === null ? '—' : formatNumber(r.p_adjusted),
      r.result === null ? 'not tested yet' : (r.significant ? 'supported' : 'not supported')]
      .map((v) => el('td', { text: String(v) })))))];
  const excluded = (summary.excluded || []).length === 0 ? [] : [el('h3', { text: 'Excluded by the protocol\'s rules' }),
    el('table', { class: 'data', id: 'excluded-table' }, el('tr', {}, ...['Participant', 'Label', 'Reasons']
      .map((h) => el('th', { text: h }))),
    ...summary.excluded.map((e) => el('tr', {}, ...[e.participant_id, e.label || '', e.reasons.join('; ')]
      .map((v) => el('td', { text: String(v) })))))];
  const node = document.getElementById('overview');
  node.replaceChildren(node.firstChild, el('p', { class: 'hint-left', text: summary.participants +
    ' completed participants analysed' + ((summary.excluded || []).length ? ' (' + summary.excluded.length +
    ' excluded)' : '') + '. Two-sided t-tests between conditions: paired within participants, ' +
    "Welch's between participants (between-subject conditions)." +
    (summary.pooled_difference ? ' Protocol versions pooled although ' + summary.pooled_difference +
      ' (analyze refuses this unless told --pool-versions).' : '') }), charts,
  ...planned, ...excluded,
  summary.comparisons.length ? tests : el('p', { text: 'Tests need two completed participants.' }));
}

// "2 of 3 passed" (the failed ones are how a study spots bots and inattentive participants).
function attentionText(checks) {
  const shown = checks.passed + checks.failed;
  return shown === 0 ? '—' : `${checks.passed} of ${shown} passed`;
}

function showParticipants(list) {
  // The condition column only for a between-subject study.
  const conditions = list.participants.some((p) => p.condition);
  const header = ['#', 'Label / Prolific id', ...(conditions ? ['Condition'] : []), 'Status', 'Step',
    'Last seen', 'Block order', 'Answers', 'Attention checks', 'Time to complete', 'Time per block'];
  const rows = list.participants.map((p) => el('tr', {
    class: 'clickable' + (p.id === selected ? ' selected' : ''), 'data-participant': p.id, tabindex: 0,
    onclick: () => select(p.id), onkeydown: (e) => { if (e.key === 'Enter') select(p.id); } },
  ...[p.id, p.preview ? 'preview' : p.prolific_pid || p.label || '', ...(conditions ? [p.condition || '—'] : []),
    STATUS_NAMES[p.status] || p.status,
    `${Math.min(p.current_step + 1, p.steps_total)} / ${p.steps_total} (${p.current_kind})`,
    ago(p.idle_seconds), p.block_order.join(' → '), p.answers, attentionText(p.attention_checks),
    duration(p.seconds_to_complete), p.block_seconds.map(duration).join(' · ')]
    .map((v) => el('td', { text: String(v) }))));
  const node = document.getElementById('participants');
  // The table is drawn again on every poll: a row that had the keyboard's focus keeps it.
  const focused = document.activeElement && document.activeElement.dataset
    ? document.activeElement.dataset.participant : undefined;
  node.replaceChildren(node.firstChild, list.participants.length === 0
    ? el('p', { text: 'Nobody yet. The participant link is /s/' + list.study + '.' })
    : el('table', { class: 'data', id: 'participant-table' },
      el('tr', {}, ...header.map((h) => el('th', { text: h }))), ...rows),
  el('p', { class: 'hint-left', text: 'Timed out: not completed and not seen for ' +
    list.timed_out_after_seconds / 60 + ' minutes. Click a participant for the details.' }));
  if (focused !== undefined) {
    const row = node.querySelector(`[data-participant="${focused}"]`);
    if (row) row.focus();
  }
}

function posteriorCharts(block, features) {
  const box = el('div', { class: 'charts', 'data-block': block.block_id });
  if (block.history.length === 0) return el('p', { text: block.block_id + ': no answers yet.' });
  if (block.prior) {
    box.append(el('p', { class: 'prior', text: `${block.block_id} continues from the posterior ` +
      `learned in ${block.prior}: its answers are part of this block's posterior.` }));
  }
  const last = block.history[block.history.length - 1];
  box.append(el('figure', { 'data-chart': 'posterior' }, barChart(features.map((f, j) =>
    ({ label: f, value: last.mean_w[j], error: last.sd_w[j] })),
  { title: `${block.block_id}: E[w | D] ± s.d. after ${last.answers} answers`, min: -1, max: 1 })));
  const xs = block.history.map((h) => h.answers);
  box.append(el('figure', { 'data-chart': 'posterior-history' }, lineChart(features.map((f, j) =>
    ({ name: f, values: block.history.map((h) => h.mean_w[j]) })), xs,
  { title: `${block.block_id}: E[w | D] over the queries`, xLabel: 'answers', min: -1, max: 1, width: 520 })));
  if (last.mean_sigma !== null && last.mean_sigma !== undefined) {  // the study learns sigma
    box.append(el('p', { class: 'sigma', 'data-sigma': block.block_id,
      text: `${block.block_id}: answer noise E[σ | D] = ${last.mean_sigma.toFixed(3)} ± ` +
        `${last.sd_sigma.toFixed(3)} (s.d.) after ${last.answers} answers` }));
    box.append(el('figure', { 'data-chart': 'sigma-history' }, lineChart(
      [{ name: 'E[σ | D]', values: block.history.map((h) => h.mean_sigma) }], xs,
      { title: `${block.block_id}: E[σ | D] over the queries`, xLabel: 'answers', min: 0,
        max: Math.max(...block.history.map((h) => h.mean_sigma + h.sd_sigma)), width: 520 })));
  }
  return box;
}

function showDetail(p) {
  const node = document.getElementById('participant-detail');
  node.hidden = !p;  // no empty section before a participant is selected
  if (!p) { node.replaceChildren(); return; }
  const remove = el('button', { class: 'danger', text: 'Delete this participant\'s data',
    onclick: async () => {
      if (!confirm('Delete every row of participant ' + p.id + '? This cannot be undone.')) return;
      const reply = await fetch(base + '/participants/' + p.id, { method: 'DELETE' });
      if (!reply.ok) alert('Participant ' + p.id + ' could not be deleted: ' + await errorOf(reply));
      selected = null;
      refresh();
    } });
  const answers = el('table', { class: 'data' },
    el('tr', {}, ...['Block', 'Role', 'Query', 'A', 'B', 'Response', 'rt (ms)', 'moved', 'replays', 'score',
      'answered (UTC)'].map((h) => el('th', { text: h }))),
    ...p.answers.map((a) => el('tr', {}, ...[a.block_id, a.role, a.query_index + 1, a.trajectory_a, a.trajectory_b, a.value, a.rt_ms ?? '', a.moved ?? '', a.replays ?? '',
      a.score === null ? '' : formatNumber(a.score), a.received_at.slice(11, 19)]
      .map((v) => el('td', { text: String(v) })))));
  node.replaceChildren(el('h2', { text: 'Participant ' + p.id + (p.prolific_pid ? ' (' + p.prolific_pid + ')' : '') }),
    el('p', { text: `${STATUS_NAMES[p.status] || p.status} · step ${Math.min(p.current_step + 1, p.steps_total)} of ` +
      `${p.steps_total} · started ${p.created_at.replace('T', ' ').slice(0, 19)} UTC · ` +
      (p.condition ? `condition ${p.condition} · ` : '') + `blocks ${p.block_order.join(' → ')}` +
      (p.ratings.length ? ' · ratings ' + p.ratings.map((r) => r.block_id + ' ' + r.rating).join(', ') : '') +
      (p.attention_checks.passed + p.attention_checks.failed
        ? ' · attention checks ' + attentionText(p.attention_checks) : '') +
      ' · time to complete ' + duration(p.seconds_to_complete) +
      (p.block_seconds.length ? ' (' + p.block_seconds.map((b) => b.block_id + ' ' + duration(b.seconds)).join(', ') + ')' : '') }),
    ...p.learning_blocks.map((b) => posteriorCharts(b, p.features)),
    el('h3', { text: 'Answers' }), p.answers.length ? answers : el('p', { text: 'No answers yet.' }),
    ...attentionChecks(p.attention_checks.checks),
    ...postSurvey(p.post_survey),
    role === 'owner' ? el('div', { class: 'actions' }, remove) : null);
}

// The participant's post-survey answers by field id (none, or hidden from a viewer: nothing).
function postSurvey(responses) {
  if (!responses || !responses.length) return [];
  const rows = responses.flatMap((r) => (typeof r === 'object' && r !== null ? Object.entries(r) : [['', r]]));
  return [el('h3', { text: 'Post-survey' }), el('table', { class: 'data', id: 'survey-table' },
    el('tr', {}, ...['Field', 'Answer'].map((h) => el('th', { text: h }))),
    ...rows.map(([field, answer]) => el('tr', {}, el('td', { text: field }),
      el('td', { text: typeof answer === 'string' ? answer : JSON.stringify(answer) }))))];
}

// The participant's answered attention checks (none: nothing shown), each with its answer.
function attentionChecks(checks) {
  if (!checks || !checks.length) return [];
  return [el('h3', { text: 'Attention checks' }), el('table', { class: 'data', id: 'attention-table' },
    el('tr', {}, ...['Block', 'Check', 'Response', 'Outcome'].map((h) => el('th', { text: h }))),
    ...checks.map((c) => el('tr', {}, ...[c.block_id, c.index + 1, c.value, c.passed ? 'passed' : 'failed']
      .map((v) => el('td', { text: String(v) })))))];
}

// The owners' audit log: who did what in the study, newest first (read only).
function showAudit(rows) {
  const node = document.getElementById('audit');
  if (!node || !rows) return;
  const recent = rows.slice(-50).reverse();
  node.replaceChildren(el('h2', { text: 'Audit log of this study' }),
    el('p', {}, el('a', { href: base + '/audit.csv', text: 'Download the whole log (CSV)' })), recent.length ? el('table', { class: 'data', id: 'audit-table' },
    el('tr', {}, ...['When (UTC)', 'Who', 'What', 'Detail', 'From'].map((h) => el('th', { text: h }))),
    ...recent.map((r) => el('tr', {}, ...[r.at.replace('T', ' ').slice(0, 19), r.actor, r.action.replace(/_/g, ' '),
      r.detail, r.address].map((v) => el('td', { text: v }))))) :
      el('p', { text: 'Nothing done in this study yet (sign-ins are in the server\'s log: /api/admin/audit).' }));
}

async function select(id) {
  selected = id;
  for (const row of document.querySelectorAll('[data-participant]')) {
    row.classList.toggle('selected', Number(row.dataset.participant) === id);
  }
  showDetail(await getJson(base + '/participants/' + id).catch(() => null));
}

async function refresh() {
  try {
    const studies = await getJson('/api/admin/studies');
    const wanted = new URLSearchParams(location.search).get('study');
    const study = studies.find((s) => s.id === wanted) || studies[0];
    if (!base) layout(study, studies, await getJson('/api/admin/me').catch(() => null));
    const [list, summary] = await Promise.all([getJson(base + '/participants'), getJson(base + '/summary')]);
    showState(study, list.counts);
    showOverview(summary);
    showParticipants(list);
    if (role === 'owner') showAudit(await getJson(base + '/audit').catch(() => null));
    if (selected !== null) {
      if (list.participants.some((p) => p.id === selected)) showDetail(await getJson(base + '/participants/' + selected));
      else { selected = null; showDetail(null); }
    }
    document.getElementById('updated').textContent = 'updated ' + new Date().toLocaleTimeString();
  } catch (error) {
    const updated = document.getElementById('updated');
    if (updated) updated.textContent = 'could not update (' + error.message + '), retrying';
  }
}

refresh();
setInterval(refresh, POLL_MS);

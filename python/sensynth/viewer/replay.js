/* sensynth replay: draws the embedded trace (id "sensynth-trace") and steps through it.
   Plain ES2017, no library, no network. The hooks (element ids, data attributes) are a
   contract: docs/replay.md. */
(function () {
  'use strict';

  var SVGNS = 'http://www.w3.org/2000/svg';
  // Okabe and Ito's palette, light tints for the regions.
  var REGION_FILLS = ['#56b4e9', '#f0e442', '#cc79a7', '#e69f00', '#009e73', '#0072b2'];
  // Viridis, light to dark: a heavier weight is a darker cell.
  var RAMP = [[253, 231, 37], [94, 201, 98], [33, 145, 140], [59, 82, 139], [68, 1, 84]];

  var trace = JSON.parse(document.getElementById('sensynth-trace').textContent);
  var steps = trace.steps;
  var model = trace.model;
  var n = steps.length;
  var grid = model.kind === 'grid' ? model.grid : null;
  var current = 0;
  var timer = null;
  var ui = {};
  var rows = [];

  function byId(id) {
    return document.getElementById(id);
  }

  function make(tag, attrs, parent) {
    var el = document.createElementNS(SVGNS, tag);
    Object.keys(attrs).forEach(function (k) {
      el.setAttribute(k, String(attrs[k]));
    });
    if (parent) {
      parent.appendChild(el);
    }
    return el;
  }

  function html(tag, text, parent) {
    var el = document.createElement(tag);
    if (text !== undefined && text !== null) {
      el.textContent = text;
    }
    if (parent) {
      parent.appendChild(el);
    }
    return el;
  }

  function key(c) {
    return c[0] + ',' + c[1];
  }

  function plural(k, word) {
    return k + ' ' + word + (k === 1 ? '' : 's');
  }

  function heat(t) {
    var x = Math.max(0, Math.min(1, t)) * (RAMP.length - 1);
    var i = Math.min(Math.floor(x), RAMP.length - 2);
    var f = x - i;
    var c = RAMP[i].map(function (v, j) {
      return Math.round(v + (RAMP[i + 1][j] - v) * f);
    });
    return 'rgb(' + c.join(',') + ')';
  }

  function before(i) {
    return i > 0 ? steps[i - 1] : trace.initial;
  }

  function beliefText(b) {
    if (grid) {
      return plural(b.cells.length, 'cell') + ' (' + plural(b.size, 'state') + ')';
    }
    return plural(b.size, 'state');
  }

  function sensingText(s, i) {
    if (s.sensor === null) {
      return 'none at this step';
    }
    return s.sensor + ': ' + (s.answer ? 'yes' : 'no') + '; belief ' +
      beliefText(before(i).belief) + ' \u2192 ' + beliefText(s.belief);
  }

  // ---- the map ------------------------------------------------------------------------

  function y(v) {
    return grid.height - 1 - v;
  }

  function placeCell(el, c) {
    el.setAttribute('x', c[0] - 0.5);
    el.setAttribute('y', y(c[1]) - 0.5);
  }

  function buildGrid(view) {
    var w = grid.width;
    var h = grid.height;
    var root = make('svg', {
      viewBox: '-1.1 -0.6 ' + (w + 1.2) + ' ' + (h + 1.2),
      role: 'img',
      'aria-labelledby': 'map-title',
      id: 'map'
    }, view);
    make('title', { id: 'map-title' }, root).textContent =
      'The grid: robot, Wumpus, belief and regions at the current step';
    var defs = make('defs', {}, root);
    var hatch = make('pattern', {
      id: 'hatch', width: 0.25, height: 0.25, patternUnits: 'userSpaceOnUse',
      patternTransform: 'rotate(45)'
    }, defs);
    make('rect', { width: 0.25, height: 0.25, fill: '#009e73', 'fill-opacity': 0.12 }, hatch);
    make('line', { x1: 0, y1: 0, x2: 0, y2: 0.25, stroke: '#009e73', 'stroke-width': 0.04 },
      hatch);
    var cells = make('g', { id: 'cells' }, root);
    var cx;
    var cy;
    for (cy = 0; cy < h; cy++) {
      for (cx = 0; cx < w; cx++) {
        placeCell(make('rect', { 'class': 'cell', width: 1, height: 1 }, cells), [cx, cy]);
      }
    }
    if (w <= 32) {
      for (cx = 0; cx < w; cx++) {
        make('text', { 'class': 'axis', x: cx, y: h - 0.1 + 0.3 }, root).textContent = cx;
      }
      for (cy = 0; cy < h; cy++) {
        make('text', { 'class': 'axis', x: -0.8, y: y(cy) + 0.1 }, root).textContent = cy;
      }
    }
    var regions = make('g', { id: 'regions' }, root);
    Object.keys(grid.regions).forEach(function (name, k) {
      grid.regions[name].forEach(function (c) {
        var r = make('rect', {
          width: 1, height: 1, fill: REGION_FILLS[k % REGION_FILLS.length],
          'fill-opacity': 0.45, 'data-role': 'region', 'data-region': name, 'data-cell': key(c)
        }, regions);
        placeCell(r, c);
        if (w <= 24) {
          make('text', { 'class': 'region-label', x: c[0], y: y(c[1]) + 0.42 }, regions)
            .textContent = name;
        }
      });
    });
    var obstacles = make('g', { id: 'obstacles' }, root);
    grid.obstacles.forEach(function (c) {
      placeCell(make('rect', {
        'class': 'obstacle', width: 1, height: 1, 'data-role': 'obstacle', 'data-cell': key(c)
      }, obstacles), c);
    });
    ui.belief = make('g', { id: 'belief-layer' }, root);
    var wr = make('g', { id: 'wumpus-regions' }, root);
    grid.wumpus_regions.forEach(function (region) {
      region.forEach(function (c) {
        placeCell(make('rect', {
          'class': 'wumpus-region', width: 0.92, height: 0.92, 'data-cell': key(c)
        }, wr), c);
      });
    });
    Array.prototype.forEach.call(wr.childNodes, function (r) {
      r.setAttribute('x', Number(r.getAttribute('x')) + 0.04);
      r.setAttribute('y', Number(r.getAttribute('y')) + 0.04);
    });
    ui.winning = make('g', { id: 'winning-layer', 'class': 'hidden' }, root);
    ui.path = make('polyline', { 'class': 'path', id: 'path', points: '' }, root);
    ui.sensed = make('rect', {
      'class': 'sensed hidden', id: 'sensed', width: 1, height: 1, 'data-role': 'sensed'
    }, root);
    ui.wumpus = trace.initial.wumpus.map(function (c, k) {
      var g = make('g', { 'class': 'wumpus', 'data-role': 'wumpus', 'data-index': k }, root);
      make('rect', { x: -0.36, y: -0.36, width: 0.72, height: 0.72, rx: 0.08 }, g);
      make('text', { x: 0, y: 0 }, g).textContent = 'W';
      return g;
    });
    var robot = make('g', { 'class': 'robot', 'data-role': 'robot', id: 'robot' }, root);
    make('circle', { r: 0.36 }, robot);
    make('text', { x: 0, y: 0 }, robot).textContent = 'R';
    ui.robot = robot;
  }

  function drawGrid(i) {
    var s = steps[i];
    var b = s.belief;
    var top = Math.max.apply(null, b.weights.concat([0]));
    var after = {};
    while (ui.belief.firstChild) {
      ui.belief.removeChild(ui.belief.firstChild);
    }
    b.cells.forEach(function (c, j) {
      var w = b.weights[j];
      var r = make('rect', {
        'class': 'belief', width: 1, height: 1, 'data-role': 'belief', 'data-cell': key(c),
        'data-weight': w, fill: heat(model.weights === 'probability' && top > 0 ? w / top : 1),
        'fill-opacity': 0.72
      }, ui.belief);
      placeCell(r, c);
      make('title', {}, r).textContent = 'possible Wumpus cell (' + key(c) + ')' +
        (model.weights === 'probability' ? ': probability ' + w : '');
      after[key(c)] = true;
    });
    if (s.sensor !== null) {
      // Cells this answer ruled out: in the belief before the step, not after.
      before(i).belief.cells.forEach(function (c) {
        if (!after[key(c)]) {
          var g = make('g', {
            'class': 'ruled-out', 'data-role': 'ruled-out', 'data-cell': key(c),
            transform: 'translate(' + c[0] + ',' + y(c[1]) + ')'
          }, ui.belief);
          make('line', { x1: -0.22, y1: -0.22, x2: 0.22, y2: 0.22 }, g);
          make('line', { x1: -0.22, y1: 0.22, x2: 0.22, y2: -0.22 }, g);
        }
      });
    }
    ui.robot.setAttribute('transform', 'translate(' + s.robot[0] + ',' + y(s.robot[1]) + ')');
    ui.robot.setAttribute('data-cell', key(s.robot));
    s.wumpus.forEach(function (c, k) {
      ui.wumpus[k].setAttribute('transform', 'translate(' + c[0] + ',' + y(c[1]) + ')');
      ui.wumpus[k].setAttribute('data-cell', key(c));
    });
    var pts = [trace.initial.robot];
    for (var j = 0; j <= i; j++) {
      pts.push(steps[j].robot);
    }
    ui.path.setAttribute('points', pts.map(function (c) {
      return c[0] + ',' + y(c[1]);
    }).join(' '));
    var m = s.sensor === null ? null : /^smell_(-?\d+)_(-?\d+)$/.exec(s.sensor);
    if (m) {
      placeCell(ui.sensed, [Number(m[1]), Number(m[2])]);
      ui.sensed.setAttribute('data-cell', m[1] + ',' + m[2]);
      ui.sensed.classList.remove('hidden');
    } else {
      ui.sensed.classList.add('hidden');
      ui.sensed.removeAttribute('data-cell');
    }
    while (ui.winning.firstChild) {
      ui.winning.removeChild(ui.winning.firstChild);
    }
    (s.winning || []).forEach(function (c) {
      placeCell(make('rect', {
        'class': 'winning', width: 1, height: 1, 'data-role': 'winning', 'data-cell': key(c)
      }, ui.winning), c);
    });
  }

  // ---- models without a grid ----------------------------------------------------------

  function buildStates(view) {
    var box = html('div', null, view);
    box.id = 'states-view';
    html('h2', 'belief states', box);
    ui.trueState = html('p', '', box);
    ui.trueState.id = 'true-state';
    ui.list = html('ul', null, box);
    ui.list.id = 'belief-states';
    ui.list.setAttribute('aria-label', 'The states of the belief');
  }

  function drawStates(i) {
    var s = steps[i];
    var b = s.belief;
    var showWin = ui.overlay.checked;
    ui.trueState.textContent = 'true state: ' + s.state;
    ui.trueState.setAttribute('data-state', s.state);
    while (ui.list.firstChild) {
      ui.list.removeChild(ui.list.firstChild);
    }
    var top = Math.max.apply(null, b.weights.concat([0]));
    b.states.forEach(function (name, j) {
      var li = html('li', null, ui.list);
      li.setAttribute('data-role', 'belief-state');
      li.setAttribute('data-state', name);
      li.setAttribute('data-weight', b.weights[j]);
      li.setAttribute('data-in-win', b.in_win[j] ? 'true' : 'false');
      if (name === s.state) {
        li.classList.add('true-state');
      }
      if (showWin && b.in_win[j]) {
        li.classList.add('in-win-shown');
      }
      html('span', name + (showWin ? (b.in_win[j] ? '  (in Win\u2081)' : '  (outside Win\u2081)') : ''), li);
      var right = html('span', model.weights === 'probability' ? String(b.weights[j]) : '', li);
      var bar = html('span', null, right);
      bar.className = 'bar';
      bar.style.width = (top > 0 ? 4 * b.weights[j] / top : 0) + 'rem';
    });
    if (b.size > b.states.length) {
      html('li', '\u2026 and ' + (b.size - b.states.length) + ' more', ui.list);
    }
  }

  // ---- panel, table, legend -----------------------------------------------------------

  function legendItem(parent, draw, label) {
    var item = html('span', null, parent);
    var icon = make('svg', { viewBox: '-0.5 -0.5 1 1', 'aria-hidden': 'true' }, item);
    draw(icon);
    html('span', label, item);
  }

  function buildLegend() {
    var box = byId('legend');
    if (!grid) {
      return;
    }
    legendItem(box, function (g) {
      make('circle', { r: 0.4, fill: '#0072b2' }, g);
    }, 'robot (R)');
    legendItem(box, function (g) {
      make('rect', { x: -0.4, y: -0.4, width: 0.8, height: 0.8, fill: '#d55e00' }, g);
    }, 'true Wumpus (W)');
    legendItem(box, function (g) {
      make('rect', { x: -0.5, y: -0.5, width: 1, height: 1, fill: heat(1) }, g);
    }, model.weights === 'probability'
      ? 'possible Wumpus cell (darker: more likely)' : 'possible Wumpus cell');
    legendItem(box, function (g) {
      make('rect', {
        x: -0.4, y: -0.4, width: 0.8, height: 0.8, fill: 'none', stroke: '#000',
        'stroke-width': 0.12, 'stroke-dasharray': '0.2 0.08'
      }, g);
    }, 'sensed cell');
    legendItem(box, function (g) {
      var x = make('g', { 'class': 'ruled-out' }, g);
      make('line', { x1: -0.3, y1: -0.3, x2: 0.3, y2: 0.3 }, x);
      make('line', { x1: -0.3, y1: 0.3, x2: 0.3, y2: -0.3 }, x);
    }, 'ruled out by the answer');
    legendItem(box, function (g) {
      make('rect', {
        x: -0.5, y: -0.5, width: 1, height: 1, fill: 'url(#hatch)', stroke: '#009e73',
        'stroke-width': 0.1
      }, g);
    }, 'winning region (toggle)');
    legendItem(box, function (g) {
      make('rect', { x: -0.5, y: -0.5, width: 1, height: 1, fill: '#3a3a3a' }, g);
    }, 'obstacle');
    Object.keys(grid.regions).forEach(function (name, k) {
      legendItem(box, function (g) {
        make('rect', {
          x: -0.5, y: -0.5, width: 1, height: 1, fill: REGION_FILLS[k % REGION_FILLS.length],
          'fill-opacity': 0.45
        }, g);
      }, 'region ' + name);
    });
  }

  function buildTable() {
    var body = byId('steps').tBodies[0];
    var frag = document.createDocumentFragment();
    steps.forEach(function (s, i) {
      var tr = html('tr', null, frag);
      tr.setAttribute('data-step', i);
      html('td', String(i), tr);
      html('td', s.move, tr);
      html('td', s.action, tr);
      html('td', s.sensor === null ? '' : (s.answer ? 'yes' : 'no'), tr);
      html('td', beliefText(s.belief), tr);
      html('td', s.f_visited ? 'F' : '', tr);
      tr.addEventListener('click', function () {
        pause();
        go(i);
      });
      rows.push(tr);
    });
    body.appendChild(frag);
  }

  function info() {
    var parts = [];
    if (model.task) {
      parts.push('task ' + model.task);
    }
    if (model.mode) {
      parts.push('mode ' + model.mode);
    }
    if (model.env) {
      parts.push('env ' + model.env);
    }
    parts.push(model.semantics + ' winning');
    parts.push('belief weights: ' + model.weights);
    parts.push(plural(n, 'step') + ', ' + plural(trace.summary.f_visits, 'F visit'));
    byId('model-info').textContent = parts.join(' \u00b7 ');
  }

  function draw(i) {
    var s = steps[i];
    if (grid) {
      drawGrid(i);
    } else {
      drawStates(i);
    }
    byId('step').textContent = i + ' / ' + (n - 1);
    byId('action').textContent = s.action + ' (' + s.kind + ')';
    byId('move').textContent = s.move;
    byId('move').setAttribute('data-move', s.move);
    byId('reason').textContent = s.reason;
    var sensing = byId('sensing');
    sensing.textContent = sensingText(s, i);
    if (s.sensor === null) {
      sensing.removeAttribute('data-sensor');
      sensing.removeAttribute('data-answer');
    } else {
      sensing.setAttribute('data-sensor', s.sensor);
      sensing.setAttribute('data-answer', s.answer ? 'true' : 'false');
    }
    var size = byId('belief-size');
    size.textContent = beliefText(s.belief) + '; before the step: ' + beliefText(before(i).belief);
    size.setAttribute('data-size', s.belief.size);
    byId('f-visits').textContent = s.f_visits + (s.f_visited ? ' (F visited at this step)' : '');
    ui.slider.value = i;
    ui.slider.setAttribute('aria-valuetext', 'step ' + i + ' of ' + (n - 1) + ': ' + s.move +
      ' ' + s.action);
    if (rows[current]) {
      rows[current].classList.remove('current');
    }
    rows[i].classList.add('current');
    keepInView(rows[i]);
  }

  // Scroll the step table (not the page) so that the current row stays visible.
  function keepInView(row) {
    var wrap = ui.tableWrap;
    if (!byId('table-box').open) {
      return;
    }
    var top = row.offsetTop;
    var margin = 2 * row.offsetHeight;
    if (top < wrap.scrollTop + margin || top > wrap.scrollTop + wrap.clientHeight - margin) {
      wrap.scrollTop = Math.max(0, top - wrap.clientHeight / 2);
    }
  }

  function go(i, keepHash) {
    var k = Math.max(0, Math.min(n - 1, Math.round(i)));
    draw(k);
    current = k;
    document.body.setAttribute('data-step', k);
    if (!keepHash) {
      try {
        history.replaceState(null, '', '#step=' + k);
      } catch (e) {
        // A sandboxed frame (a notebook's srcdoc) may refuse: the page still works.
      }
    }
  }

  function play() {
    if (timer !== null) {
      return;
    }
    if (current >= n - 1) {
      go(0);
    }
    ui.play.setAttribute('aria-pressed', 'true');
    ui.play.setAttribute('aria-label', 'Pause (space)');
    ui.play.textContent = 'pause';
    timer = setInterval(function () {
      if (current >= n - 1) {
        pause();
      } else {
        go(current + 1);
      }
    }, 1000 / Number(ui.speed.value));
  }

  function pause() {
    if (timer === null) {
      return;
    }
    clearInterval(timer);
    timer = null;
    ui.play.setAttribute('aria-pressed', 'false');
    ui.play.setAttribute('aria-label', 'Play (space)');
    ui.play.textContent = 'play';
  }

  function toggle() {
    if (timer === null) {
      play();
    } else {
      pause();
    }
  }

  function fromHash() {
    var m = /^#step=(\d+)$/.exec(location.hash);
    return m ? Number(m[1]) : null;
  }

  function onKey(e) {
    if (e.altKey || e.ctrlKey || e.metaKey) {
      return;
    }
    var t = e.target;
    var tag = t && t.tagName ? t.tagName.toUpperCase() : '';
    if (tag === 'SELECT' || tag === 'TEXTAREA') {
      return;
    }
    if (e.key === ' ') {
      // A focused button or checkbox answers space itself (the platform's behaviour).
      if (tag === 'BUTTON' || tag === 'SUMMARY' || (tag === 'INPUT' && t.type === 'checkbox')) {
        return;
      }
      e.preventDefault();
      toggle();
      return;
    }
    var to = null;
    if (e.key === 'ArrowLeft') {
      to = current - 1;
    } else if (e.key === 'ArrowRight') {
      to = current + 1;
    } else if (e.key === 'Home') {
      to = 0;
    } else if (e.key === 'End') {
      to = n - 1;
    }
    if (to !== null) {
      e.preventDefault();
      pause();
      go(to);
    }
  }

  function start() {
    var view = byId('view');
    ui.slider = byId('slider');
    ui.play = byId('play');
    ui.speed = byId('speed');
    ui.overlay = byId('overlay');
    ui.tableWrap = byId('steps').parentNode;
    ui.slider.max = n - 1;
    info();
    if (grid) {
      buildGrid(view);
    } else {
      buildStates(view);
    }
    buildLegend();
    buildTable();
    if (!grid) {
      byId('table-box').open = true;
    }
    ui.slider.addEventListener('input', function () {
      pause();
      go(Number(ui.slider.value));
    });
    byId('first').addEventListener('click', function () {
      pause();
      go(0);
    });
    byId('prev').addEventListener('click', function () {
      pause();
      go(current - 1);
    });
    byId('next').addEventListener('click', function () {
      pause();
      go(current + 1);
    });
    byId('last').addEventListener('click', function () {
      pause();
      go(n - 1);
    });
    ui.play.addEventListener('click', toggle);
    ui.speed.addEventListener('change', function () {
      if (timer !== null) {
        pause();
        play();
      }
    });
    byId('table-box').addEventListener('toggle', function () {
      keepInView(rows[current]);
    });
    ui.overlay.addEventListener('change', function () {
      if (grid) {
        ui.winning.classList.toggle('hidden', !ui.overlay.checked);
      }
      draw(current);
    });
    document.addEventListener('keydown', onKey);
    window.addEventListener('hashchange', function () {
      var h = fromHash();
      if (h !== null && h !== current) {
        go(h, h <= n - 1);  // a step past the end shows the last one, and says so
      }
    });
    var first = fromHash();
    go(first === null ? 0 : first, first === null);
    document.documentElement.setAttribute('data-ready', 'true');
    if (window.performance && performance.mark) {
      performance.mark('sensynth-ready');
    }
  }

  start();
}());

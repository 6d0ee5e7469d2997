/* urblc 3-D view: the design view and the playback of a trajectory (BSD-3-Clause, urblc).
 *
 * Reads the JSON block #urblc-data written by urblc/view/html.py (its docstring describes
 * it) and draws it with three.js (THREE and OrbitControls, inlined before this script).
 * Frames: world ENU (z up); the vehicle group is the root (body, FLU) frame, placed at the
 * trajectory's pose. Nothing is logged to the console; errors are shown on the page and kept
 * in window.urblc.errors. State for tests: window.urblc, mirrored as JSON in #urblc-state.
 */
(function () {
  'use strict';

  const data = JSON.parse(document.getElementById('urblc-data').textContent);
  const V = data.vehicle;
  const T = data.trajectory || null;
  const C = data.camera; // direction, fov, margin, framings, minimum vehicle size, see-through
  const W = data.world; // the planes: grids at the water surface and sea floor (or one grid)
  const playback = data.kind === 'playback' && T !== null;
  const stateEl = document.getElementById('urblc-state');
  const container = document.getElementById('urblc-view');
  const errors = [];

  const api = {
    ready: false,
    kind: data.kind,
    time: playback ? T.time[0] : 0,
    frames: playback ? T.time.length : 0,
    duration: playback ? T.time[T.time.length - 1] - T.time[0] : 0,
    pose: { position: [0, 0, 0], quaternion: [0, 0, 0, 1] },
    rpy: [0, 0, 0],
    playing: false,
    speed: 1,
    errors: errors,
    planes: [], // the water surface and sea floor, where drawn
    grids: [], // the heights [m] of the grids drawn
    vehicleScale: 1, // the vehicle is drawn this many times life size (to stay visible)
    viewport: [0, 0], // the canvas's size [CSS px] when last drawn
    setTime: function () {},
    play: function () {},
    pause: function () {},
  };
  window.urblc = api;

  // ---------------------------------------------------------------- page elements
  function el(tag, attrs, parent, text) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attrs || {})) node.setAttribute(key, value);
    if (text !== undefined) node.textContent = text;
    if (parent) parent.appendChild(node);
    return node;
  }
  const fmt = (x, digits) => {
    const v = Math.abs(x) < 0.5 * Math.pow(10, -digits) ? 0 : x; // no "-0.000"
    return (v >= 0 ? '+' : '\u2212') + Math.abs(v).toFixed(digits);
  };
  const vec = (a, digits) => '(' + a.map((x) => fmt(x, digits)).join(', ') + ')';

  const panel = el('div', { id: 'panel', class: 'box' }, container);
  const stopped = playback && T.interrupted !== null && T.interrupted !== undefined;
  const stoppedText = stopped ? 'interrupted at ' + Number(T.interrupted.toPrecision(6)) + ' s' : '';
  el(
    'h1',
    {},
    panel,
    V.name +
      (playback ? ' \u2014 ' + T.source + (stopped ? ' (' + stoppedText + ')' : '') : ' \u2014 design view')
  );
  if (V.description) el('p', { class: 'description' }, panel, V.description);
  const errorBox = el('div', { id: 'errors', class: 'box', hidden: '' }, container);

  function showError(message) {
    errors.push(String(message));
    errorBox.hidden = false;
    el('p', {}, errorBox, String(message));
    writeState();
  }
  window.addEventListener('error', (event) => showError(event.message || 'error'));
  window.addEventListener('unhandledrejection', (event) => showError(String(event.reason)));

  function writeState() {
    stateEl.textContent = JSON.stringify({
      ready: api.ready,
      kind: api.kind,
      time: api.time,
      frames: api.frames,
      playing: api.playing,
      speed: api.speed,
      pose: api.pose,
      rpy: api.rpy,
      planes: api.planes,
      grids: api.grids,
      vehicleScale: api.vehicleScale,
      viewport: api.viewport,
      errors: errors,
    });
  }
  writeState();

  // ---------------------------------------------------------------- renderer, scene, camera
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true });
  } catch (err) {
    showError('This browser cannot draw WebGL, which the 3-D view needs (' + err.message + ').');
    return;
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setSize(window.innerWidth, window.innerHeight);
  container.appendChild(renderer.domElement);
  const labelLayer = el('div', { id: 'labels' }, container);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(playback ? 0xcfe1ec : 0xe9eef2);

  const lo = new THREE.Vector3().fromArray(V.bounds.min);
  const hi = new THREE.Vector3().fromArray(V.bounds.max);
  const centre = lo.clone().add(hi).multiplyScalar(0.5);
  const size = Math.max(hi.clone().sub(lo).length(), 0.05); // vehicle diagonal [m]

  const camera = new THREE.PerspectiveCamera(C.fov, window.innerWidth / window.innerHeight, 1, 2);
  camera.up.set(0, 0, 1); // ENU: z up (before the controls read it)
  scene.add(camera);
  const headlight = new THREE.DirectionalLight(0xffffff, 1.6);
  headlight.position.set(0.4, 1, 1);
  headlight.target.position.set(0, 0, -1); // in front of the camera, wherever it is (the
  camera.add(headlight, headlight.target); // default target, the world origin, is not)
  scene.add(new THREE.HemisphereLight(0xffffff, 0x506070, 1.5));
  const sun = new THREE.DirectionalLight(0xffffff, 0.8);
  sun.position.set(1, 2, 4);
  scene.add(sun);

  const controls = new OrbitControls(camera, renderer.domElement);
  controls.zoomToCursor = false;

  // ---------------------------------------------------------------- helpers: arrows, labels
  const SHAFT = new THREE.CylinderGeometry(1, 1, 1, 12).translate(0, 0.5, 0);
  const HEAD = new THREE.ConeGeometry(1, 1, 20).translate(0, 0.5, 0);
  const Y = new THREE.Vector3(0, 1, 0);

  function onTop(material) {
    material.depthTest = false;
    material.transparent = true;
    return material;
  }

  class Arrow extends THREE.Group {
    constructor(color, thickness, top) {
      super();
      const material = new THREE.MeshStandardMaterial({ color: color, roughness: 0.5 });
      if (top) onTop(material);
      this.thickness = thickness;
      this.shaft = new THREE.Mesh(SHAFT, material);
      this.head = new THREE.Mesh(HEAD, material);
      if (top) this.shaft.renderOrder = this.head.renderOrder = 10;
      this.add(this.shaft, this.head);
    }
    set(origin, direction, length) {
      this.position.copy(origin);
      this.visible = length > 1e-6;
      if (!this.visible) return;
      this.quaternion.setFromUnitVectors(Y, direction.clone().normalize());
      const head = Math.min(0.4 * length, 6 * this.thickness);
      this.shaft.scale.set(this.thickness, length - head, this.thickness);
      this.head.position.y = length - head;
      this.head.scale.set(2.4 * this.thickness, head, 2.4 * this.thickness);
    }
  }

  const labels = [];
  let labelsOn = true;
  function addLabel(text, object, offset, cls, onVehicle) {
    const node = el('div', { class: 'label ' + (cls || '') }, labelLayer, text);
    const label = {
      node: node,
      object: object,
      offset: offset || new THREE.Vector3(),
      onVehicle: Boolean(onVehicle), // hidden when the vehicle is too small to tell them apart
    };
    labels.push(label);
    return label;
  }
  const projected = new THREE.Vector3();
  function placeLabels() {
    const w = renderer.domElement.clientWidth;
    const h = renderer.domElement.clientHeight;
    const distance = camera.position.distanceTo(vehicle.getWorldPosition(projected));
    const pixels = (size / (2 * distance * Math.tan((camera.fov * Math.PI) / 360))) * h;
    for (const label of labels) {
      let visible = labelsOn && label.object.visible && (!label.onVehicle || pixels > 150);
      for (let o = label.object.parent; visible && o; o = o.parent) visible = o.visible;
      if (visible) {
        label.object.updateWorldMatrix(true, false);
        projected.copy(label.offset).applyMatrix4(label.object.matrixWorld).project(camera);
        visible = projected.z > -1 && projected.z < 1;
      }
      label.node.style.display = visible ? '' : 'none';
      if (visible) {
        const x = ((projected.x + 1) / 2) * w;
        const y = ((1 - projected.y) / 2) * h;
        label.node.style.transform = 'translate(' + x.toFixed(1) + 'px,' + y.toFixed(1) + 'px)';
      }
    }
  }

  function colour(rgba) {
    return new THREE.Color().setRGB(rgba[0], rgba[1], rgba[2], THREE.SRGBColorSpace);
  }

  // ---------------------------------------------------------------- the vehicle (root frame)
  const vehicle = new THREE.Group();
  vehicle.name = V.name;
  scene.add(vehicle);
  for (const link of V.links) {
    for (const visual of link.visuals) {
      let geometry;
      if (visual.shape === 'box') {
        geometry = new THREE.BoxGeometry(visual.size[0], visual.size[1], visual.size[2]);
      } else if (visual.shape === 'cylinder') {
        geometry = new THREE.CylinderGeometry(visual.radius, visual.radius, visual.length, 40);
        geometry.rotateX(Math.PI / 2); // three's cylinders are along y, URDF's along z
      } else if (visual.shape === 'sphere') {
        geometry = new THREE.SphereGeometry(visual.radius, 32, 16);
      } else if (visual.shape === 'mesh') {
        geometry = new THREE.BufferGeometry();
        geometry.setAttribute(
          'position',
          new THREE.Float32BufferAttribute(new Float32Array(visual.vertices), 3)
        );
        geometry.setIndex(visual.faces);
        geometry.computeVertexNormals();
      } else {
        continue;
      }
      // parts that would hide a thruster from the usual views are drawn see-through
      const alpha = visual.see_through ? Math.min(visual.color[3], C.see_through_opacity) : visual.color[3];
      const material = new THREE.MeshStandardMaterial({
        color: colour(visual.color),
        roughness: 0.65,
        metalness: 0.05,
        transparent: alpha < 1,
        opacity: alpha,
        depthWrite: alpha >= 1,
        side: visual.shape === 'mesh' ? THREE.DoubleSide : THREE.FrontSide,
      });
      const mesh = new THREE.Mesh(geometry, material);
      mesh.name = link.name;
      mesh.position.fromArray(visual.position);
      mesh.quaternion.fromArray(visual.quaternion); // x, y, z, w
      vehicle.add(mesh);
      if (visual.see_through) {
        mesh.renderOrder = 1; // after the other translucent parts
        const outline = new THREE.LineSegments(
          new THREE.EdgesGeometry(geometry),
          new THREE.LineBasicMaterial({ color: colour(visual.color), transparent: true, opacity: 0.6 })
        );
        mesh.add(outline); // the part's outline stays, so the frame still reads
      }
      if (visual.label) {
        const edges = new THREE.LineSegments(
          new THREE.EdgesGeometry(geometry),
          new THREE.LineBasicMaterial({ color: 0xd62728 })
        );
        mesh.add(edges);
        addLabel(visual.label, mesh, new THREE.Vector3(), 'note', true);
      }
    }
  }

  // body axes on the vehicle (small), world axes at the origin
  function axes(parent, length, thickness, names, top) {
    const dirs = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];
    const colours = [0xd62728, 0x2ca02c, 0x1f5fd6];
    const group = new THREE.Group();
    dirs.forEach((d, k) => {
      const arrow = new Arrow(colours[k], thickness, top);
      arrow.set(new THREE.Vector3(), d, length);
      group.add(arrow);
      if (names) addLabel(names[k], group, d.clone().multiplyScalar(length * 1.08), 'axis axis-' + 'xyz'[k]);
    });
    parent.add(group);
    return group;
  }

  // ---------------------------------------------------------------- design view
  const markerGroup = new THREE.Group();
  vehicle.add(markerGroup);
  function marker(position, color, name, title) {
    const material = onTop(new THREE.MeshStandardMaterial({ color: color, roughness: 0.4 }));
    const ball = new THREE.Mesh(new THREE.SphereGeometry(size * 0.022, 24, 12), material);
    ball.renderOrder = 11;
    ball.position.fromArray(position);
    markerGroup.add(ball);
    const label = addLabel(name, ball, new THREE.Vector3(), 'marker marker-' + name, true);
    label.node.title = title;
    return ball;
  }
  const cg = V.cg;
  const cb = V.cb;
  marker(cg, 0xc2185b, 'G', 'centre of gravity ' + vec(cg, 3) + ' m');
  marker(cb, 0x0097a7, 'B', 'centre of buoyancy ' + vec(cb, 3) + ' m');

  const thrusterArrows = V.thrusters.map((thruster) => {
    const arrow = new Arrow(0xff7f0e, size * 0.008, true);
    const origin = new THREE.Vector3().fromArray(thruster.position);
    const axis = new THREE.Vector3().fromArray(thruster.axis).normalize();
    vehicle.add(arrow);
    const tip = new THREE.Object3D();
    vehicle.add(tip);
    addLabel(thruster.name, tip, new THREE.Vector3(), 'thruster', true);
    return { arrow: arrow, origin: origin, axis: axis, tip: tip };
  });
  function setThrusterArrow(item, length) {
    const direction = length >= 0 ? item.axis : item.axis.clone().negate();
    item.arrow.set(item.origin, direction, Math.abs(length));
    const reach = Math.max(Math.abs(length), size * 0.06);
    item.tip.position.copy(item.origin).addScaledVector(direction, reach * 1.1);
  }

  const info = el('div', { id: 'readout' }, panel);
  if (!playback) {
    const arrowLength = size * 0.38;
    thrusterArrows.forEach((item) => setThrusterArrow(item, arrowLength));
    axes(scene, size * 0.6, size * 0.004, ['x', 'y', 'z'], false);
    const bg = cb.map((b, k) => b - cg[k]);
    const rows = [
      ['mass', V.mass.toFixed(3) + ' kg'],
      ['displaced volume', (V.volume * 1000).toFixed(3) + ' L'],
      ['net buoyancy', fmt(V.net_buoyancy, 2) + ' N'],
      ['G (centre of gravity)', vec(cg, 3) + ' m'],
      ['B (centre of buoyancy)', vec(cb, 3) + ' m'],
      ['B \u2212 G', vec(bg, 3) + ' m'],
    ];
    const table = el('table', {}, info);
    for (const [key, value] of rows) {
      const tr = el('tr', {}, table);
      el('th', {}, tr, key);
      el('td', {}, tr, value);
    }
    const details = el('details', {}, info);
    el('summary', {}, details, V.thrusters.length + ' thrusters (root frame)');
    const list = el('table', { class: 'thrusters' }, details);
    const head = el('tr', {}, list);
    el('th', {}, head, 'thruster');
    el('th', {}, head, 'rotor centre [m]');
    el('th', {}, head, 'axis');
    for (const thruster of V.thrusters) {
      const tr = el('tr', {}, list);
      el('td', {}, tr, thruster.name);
      el('td', {}, tr, vec(thruster.position, 3));
      el('td', {}, tr, vec(thruster.axis, 3));
    }
  }

  // ---------------------------------------------------------------- floor / water surface
  function niceStep(x) {
    const p = Math.pow(10, Math.floor(Math.log10(x)));
    const m = x / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }
  const path = { min: lo.clone(), max: hi.clone() };
  if (playback) {
    path.min.set(Infinity, Infinity, Infinity);
    path.max.set(-Infinity, -Infinity, -Infinity);
    for (let i = 0; i < api.frames; i++) {
      const p = new THREE.Vector3().fromArray(T.position, 3 * i);
      path.min.min(p);
      path.max.max(p);
    }
  }
  const pathCentre = path.min.clone().add(path.max).multiplyScalar(0.5);
  const pathSize = path.max.clone().sub(path.min).length();
  // the planes (urblc/view/scene.py world_data): in a playback a grid at the water surface
  // and one at the sea floor, where the vehicle has them, and nowhere between; a design view
  // (or a run without either) has one grid under the vehicle
  const FILLS = {
    'water surface': { color: 0x2f8fd0, opacity: 0.22, text: 'water surface (translucent blue)' },
    'sea floor': { color: 0xb89a64, opacity: 0.55, text: 'sea floor (sand)' },
  };
  // a square grid in the x-y plane, centred on its origin, each line cut at every crossing:
  // short segments, so that a line reaching behind the camera does not drop out whole (as
  // it does in some software renderers)
  function gridLines(width, cells, color) {
    const points = [];
    const half = width / 2;
    const step = width / cells;
    for (let i = 0; i <= cells; i++) {
      const u = -half + i * step;
      for (let j = 0; j < cells; j++) {
        const a = -half + j * step;
        points.push(u, a, 0, u, a + step, 0, a, u, 0, a + step, u, 0);
      }
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
    return new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: color }));
  }
  let worldReach = pathSize; // [m] how far the planes reach from the path, for the far plane
  const planeTexts = [];
  for (const p of W.planes) {
    const fill = FILLS[p.name] || null;
    if (fill) {
      const mesh = new THREE.Mesh(
        new THREE.PlaneGeometry(p.size, p.size),
        new THREE.MeshBasicMaterial({
          color: fill.color,
          transparent: true,
          opacity: fill.opacity,
          side: THREE.DoubleSide,
          depthWrite: false,
        })
      );
      mesh.position.set(p.centre[0], p.centre[1], p.z);
      mesh.name = p.name;
      mesh.renderOrder = -2;
      scene.add(mesh);
      api.planes.push(p.name);
    }
    const grid = gridLines(p.size, Math.round(p.size / p.step), 0x8d99a5);
    grid.position.set(p.centre[0], p.centre[1], p.z);
    // drawn after its fill, in the same plane (an offset would not survive the depth
    // buffer's resolution metres away)
    grid.material.transparent = true;
    grid.renderOrder = -1;
    grid.name = 'grid: ' + p.name;
    scene.add(grid);
    api.grids.push(p.z);
    worldReach = Math.max(worldReach, Math.abs(p.z - pathCentre.z) + p.size);
    planeTexts.push(
      (fill ? fill.text : 'grid') + ' at z = ' + Number(p.z.toFixed(2)) + ' m (' +
        Number(p.step.toPrecision(3)) + ' m squares)'
    );
  }
  el('p', { class: 'small' }, panel, planeTexts.join('; '));
  if (V.see_through && V.see_through.length) {
    el('p', { class: 'small' }, panel, 'drawn see-through so that the thrusters show: ' + V.see_through.join(', '));
  }

  // ---------------------------------------------------------------- camera placement
  // (urblc/view/scene.py CAMERA and camera_position: the tests use the same numbers)
  const viewDirection = new THREE.Vector3().fromArray(C.direction).normalize();
  const fov = (camera.fov * Math.PI) / 180;
  function clip() {
    // near and far planes for the camera's distance now (it changes as one zooms)
    const distance = camera.position.distanceTo(controls.target);
    camera.near = Math.max(distance / 200, 1e-4);
    camera.far = distance * 50 + 2 * worldReach;
    camera.updateProjectionMatrix();
  }
  function frame(target, diagonal) {
    const distance = (diagonal / 2 / Math.tan(fov / 2)) * C.margin;
    controls.target.copy(target);
    camera.position.copy(target).addScaledVector(viewDirection, distance);
    clip();
    controls.update();
  }
  // a playback draws the vehicle at least C.min_vehicle_pixels tall (its diagonal), scaled
  // up about its root origin when the camera is far (the whole path), life size otherwise
  let onScale = () => {};
  function scaleVehicle() {
    if (!playback) return;
    const h = api.viewport[1] || window.innerHeight;
    const distance = Math.max(camera.position.distanceTo(vehicle.position), 1e-9);
    const pixels = (size / (2 * distance * Math.tan(fov / 2))) * h;
    const scale = Math.max(1, C.min_vehicle_pixels / pixels);
    vehicle.scale.setScalar(scale);
    api.vehicleScale = scale;
    onScale(scale);
  }

  // ---------------------------------------------------------------- playback
  let requestRender = () => {};
  if (playback) {
    const n = api.frames;
    const times = T.time;
    const t0 = times[0];
    const t1 = times[n - 1];
    const thrustMax = T.thrust
      ? T.thrust.reduce((m, column) => column.reduce((a, f) => Math.max(a, Math.abs(f)), m), 1e-9)
      : 1;
    const thrustScale = (size * 0.45) / thrustMax; // [m/N]: the largest thrust is 0.45 sizes
    const worldAxes = pathSize > 0 ? Math.max(size, niceStep(pathSize / 6)) : size;
    axes(scene, worldAxes, size * 0.005, ['x', 'y', 'z'], false);
    axes(vehicle, size * 0.35, size * 0.003, null, true);
    markerGroup.visible = false;

    // trail: the whole path (faint) and the part travelled so far
    const full = new THREE.BufferGeometry();
    full.setAttribute('position', new THREE.Float32BufferAttribute(T.position, 3));
    scene.add(
      new THREE.Line(
        full,
        new THREE.LineBasicMaterial({ color: 0x35506a, transparent: true, opacity: 0.35 })
      )
    );
    const travelled = new Float32Array(3 * (n + 1));
    travelled.set(T.position);
    const trailGeometry = new THREE.BufferGeometry();
    const trailAttribute = new THREE.BufferAttribute(travelled, 3);
    trailGeometry.setAttribute('position', trailAttribute);
    const trail = new THREE.Line(trailGeometry, new THREE.LineBasicMaterial({ color: 0xe8590c }));
    trail.frustumCulled = false;
    scene.add(trail);
    let patched = -1; // the vertex holding the current (interpolated) position

    // controls
    const bar = el('div', { id: 'controls', class: 'box' }, container);
    const playButton = el('button', { id: 'play', type: 'button', title: 'play / pause (space)' }, bar, 'Play');
    const scrubber = el('input', {
      id: 'scrubber',
      type: 'range',
      min: String(t0),
      max: String(t1),
      step: 'any',
      value: String(t0),
      'aria-label': 'time [s]',
    }, bar);
    const speedSelect = el('select', { id: 'speed', title: 'playback speed' }, bar);
    for (const s of [0.25, 0.5, 1, 2, 4, 8]) {
      const option = el('option', { value: String(s) }, speedSelect, s + '\u00d7');
      if (s === 1) option.selected = true;
    }
    const followLabel = el('label', { title: 'keep the vehicle in the middle' }, bar);
    const follow = el('input', { id: 'follow', type: 'checkbox' }, followLabel);
    follow.checked = true;
    followLabel.appendChild(document.createTextNode(' follow'));
    const labelToggleLabel = el('label', {}, bar);
    const labelToggle = el('input', { id: 'labels-on', type: 'checkbox' }, labelToggleLabel);
    labelToggle.checked = true;
    labelToggleLabel.appendChild(document.createTextNode(' labels'));
    const pathButton = el('button', { id: 'frame-path', type: 'button' }, bar, 'Whole path');

    const readout = el('table', {}, info);
    const cells = {};
    for (const [key, title] of [
      ['time', 'time'],
      ['position', 'position x, y, z'],
      ['attitude', 'roll, pitch, yaw'],
      ['scale', 'vehicle drawn'],
    ]) {
      const tr = el('tr', {}, readout);
      el('th', {}, tr, title);
      cells[key] = el('td', { id: 'readout-' + key }, tr);
    }
    if (stopped) {
      const tr = el('tr', {}, readout);
      el('th', {}, tr, 'run');
      el('td', { id: 'readout-interrupted' }, tr, stoppedText);
    }
    onScale = (scale) => {
      cells.scale.textContent =
        scale > 1.005 ? Number(scale.toPrecision(2)) + '\u00d7 life size, to stay visible' : 'life size';
    };
    let thrustCells = null;
    if (T.thrust) {
      const tr = el('tr', {}, readout);
      el('th', {}, tr, 'thrust');
      const td = el('td', { id: 'readout-thrust', class: 'thrust' }, tr);
      thrustCells = T.thrusters.map((name) => el('span', {}, td));
      el('p', { class: 'small' }, panel, 'thrust arrows: ' + (thrustScale * 10).toFixed(3) + ' m per 10 N (at life size), on the rotor axis, pointing along the force on the vehicle');
    } else {
      el('p', { class: 'small' }, panel, 'this trajectory has no thrust columns: no thrust arrows');
      thrusterArrows.forEach((item) => setThrusterArrow(item, size * 0.15));
    }

    const qa = new THREE.Quaternion();
    const qb = new THREE.Quaternion();
    const here = new THREE.Vector3();
    const last = new THREE.Vector3().fromArray(T.position, 0);

    function index(t) {
      let a = 0;
      let b = n - 1;
      while (b - a > 1) {
        const m = (a + b) >> 1;
        if (times[m] <= t) a = m;
        else b = m;
      }
      return a;
    }

    api.setTime = function (t) {
      t = Number(t);
      if (!Number.isFinite(t)) t = t0;
      t = Math.min(Math.max(t, t0), t1);
      const i = index(t);
      const j = Math.min(i + 1, n - 1);
      const s = j > i ? (t - times[i]) / (times[j] - times[i]) : 0;
      here.fromArray(T.position, 3 * i).lerp(new THREE.Vector3().fromArray(T.position, 3 * j), s);
      qa.fromArray(T.quaternion, 4 * i);
      qb.fromArray(T.quaternion, 4 * j);
      const q = new THREE.Quaternion().slerpQuaternions(qa, qb, s).normalize();
      vehicle.position.copy(here);
      vehicle.quaternion.copy(q);
      if (follow.checked) {
        const delta = here.clone().sub(last);
        camera.position.add(delta);
        controls.target.add(delta);
        controls.update();
      }
      last.copy(here);
      // trail up to now
      if (patched >= 0 && patched < n) {
        travelled.set(T.position.slice(3 * patched, 3 * patched + 3), 3 * patched);
      }
      patched = i + 1;
      travelled.set([here.x, here.y, here.z], 3 * patched);
      trailGeometry.setDrawRange(0, i + 2);
      trailAttribute.needsUpdate = true;
      // thrust
      if (T.thrust) {
        T.thrust.forEach((column, k) => {
          const f = column[i] + (column[j] - column[i]) * s;
          setThrusterArrow(thrusterArrows[k], f * thrustScale);
          thrustCells[k].textContent = T.thrusters[k] + ' ' + fmt(f, 2) + ' N';
        });
      }
      // readout (roll, pitch, yaw as the CSV: R = Rz(yaw) Ry(pitch) Rx(roll))
      const { x, y, z, w } = q;
      const roll = Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
      const pitch = Math.asin(Math.min(1, Math.max(-1, 2 * (w * y - z * x))));
      const yaw = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
      const deg = 180 / Math.PI;
      api.time = t;
      api.pose = { position: [here.x, here.y, here.z], quaternion: [x, y, z, w] };
      api.rpy = [roll * deg, pitch * deg, yaw * deg];
      cells.time.textContent = t.toFixed(2) + ' s of ' + t1.toFixed(2) + ' s';
      cells.position.textContent = vec(api.pose.position, 3) + ' m';
      cells.attitude.textContent = vec(api.rpy, 1) + ' \u00b0';
      if (Number(scrubber.value) !== t) scrubber.value = String(t);
      requestRender();
    };

    let wallStart = 0;
    let timeStart = t0;
    api.play = function () {
      if (api.time >= t1) api.setTime(t0);
      api.playing = true;
      wallStart = performance.now();
      timeStart = api.time;
      playButton.textContent = 'Pause';
      requestRender();
    };
    api.pause = function () {
      api.playing = false;
      playButton.textContent = 'Play';
      writeState();
    };
    api.advance = function (now) {
      if (!api.playing) return;
      const t = timeStart + ((now - wallStart) / 1000) * api.speed;
      api.setTime(t);
      if (t >= t1) api.pause();
    };
    playButton.addEventListener('click', () => (api.playing ? api.pause() : api.play()));
    scrubber.addEventListener('input', () => {
      api.setTime(Number(scrubber.value));
      timeStart = api.time;
      wallStart = performance.now();
    });
    speedSelect.addEventListener('change', () => {
      api.speed = Number(speedSelect.value);
      timeStart = api.time;
      wallStart = performance.now();
      writeState();
    });
    labelToggle.addEventListener('change', () => {
      labelsOn = labelToggle.checked;
      requestRender();
    });
    pathButton.addEventListener('click', () => {
      follow.checked = false;
      frame(pathCentre, pathSize + 2 * size);
      requestRender();
    });
    window.addEventListener('keydown', (event) => {
      if (event.target.closest && event.target.closest('button, select, input:not([type=range])')) {
        return; // their own keys
      }
      const frameStep = (t1 - t0) / Math.max(n - 1, 1);
      if (event.key === ' ') {
        event.preventDefault();
        if (api.playing) api.pause();
        else api.play();
      } else if (event.key === 'ArrowRight' && event.target === document.body) {
        api.setTime(api.time + frameStep);
      } else if (event.key === 'ArrowLeft' && event.target === document.body) {
        api.setTime(api.time - frameStep);
      }
    });

    frame(new THREE.Vector3().fromArray(T.position, 0), size * C.playback_frame);
    last.fromArray(T.position, 0);
    // #t=<seconds> opens paused at that time (used by the tests); #speed=<factor>; #view=path
    const params = new URLSearchParams(window.location.hash.slice(1));
    if (params.has('speed')) {
      const s = Number(params.get('speed'));
      if ([0.25, 0.5, 1, 2, 4, 8].includes(s)) {
        api.speed = s;
        speedSelect.value = String(s);
      }
    }
    api.setTime(t0);
    if (params.get('view') === 'path') pathButton.click(); // #view=path: the whole path
    if (params.has('t')) api.setTime(Number(params.get('t')));
    else api.play();
  } else {
    frame(centre, size * C.design_frame);
  }

  // ---------------------------------------------------------------- legend, notes
  const legend = el('div', { id: 'legend', class: 'box' }, container);
  for (const [cls, text] of [
    ['axis-x', 'x'],
    ['axis-y', 'y'],
    ['axis-z', 'z (up)'],
  ]) {
    el('span', { class: 'swatch ' + cls }, legend, text);
  }
  if (!playback) {
    el('span', { class: 'swatch marker-G' }, legend, 'G gravity');
    el('span', { class: 'swatch marker-B' }, legend, 'B buoyancy');
    el('span', { class: 'swatch thruster' }, legend, 'thruster axis');
  } else {
    el('span', { class: 'swatch thruster' }, legend, T.thrust ? 'thrust' : 'thruster axis');
    el('span', { class: 'swatch trail' }, legend, 'trail');
  }
  el('span', { class: 'hint' }, legend, 'drag: orbit \u00b7 right-drag: pan \u00b7 wheel: zoom');
  if (data.notes && data.notes.length) {
    const notes = el('div', { id: 'notes', class: 'box' }, container);
    el('h2', {}, notes, 'Notes');
    for (const note of data.notes) el('p', {}, notes, note);
  }

  // ---------------------------------------------------------------- render loop (on demand)
  let dirty = true;
  requestRender = () => {
    dirty = true;
  };
  controls.addEventListener('change', requestRender);
  // keep the vehicle clear of the panel: shift the picture right by half the panel's width
  function fit() {
    const w = window.innerWidth;
    const h = window.innerHeight;
    camera.aspect = w / h;
    const shift = w > 700 ? Math.min(panel.getBoundingClientRect().right / 2, w * 0.2) : 0;
    camera.setViewOffset(w, h, -shift, 0, w, h);
    camera.updateProjectionMatrix();
    renderer.setSize(w, h);
    requestRender();
  }
  fit();
  window.addEventListener('resize', fit);
  function tick(now) {
    if (playback && api.playing) api.advance(now);
    if (dirty) {
      dirty = false;
      clip();
      api.viewport = [renderer.domElement.clientWidth, renderer.domElement.clientHeight];
      scaleVehicle();
      renderer.render(scene, camera);
      placeLabels();
      api.ready = true;
      writeState();
    }
    window.requestAnimationFrame(tick);
  }
  window.requestAnimationFrame(tick);
})();

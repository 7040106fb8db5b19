// 3D playback of a co-simulation run (written by `master run --animate` and
// `master animate`). The page carries its scene (#scene: elements, sizes,
// wheels, hinges, channel names and scales) and the recorded poses
// (#frames: base64 of zlib-deflated little-endian int32, channel after
// channel, each quantised by its scale and delta-coded along the frames).
// World frame as in the results: X along the initial heading, Y left, Z up.
'use strict';

(async function main() {
  const failBox = document.getElementById('fail');
  const fail = (message) => {
    failBox.textContent = message;
    failBox.hidden = false;
    console.error(message);
  };
  window.addEventListener('error', (e) => fail(`playback error: ${e.message}`));

  const scene0 = JSON.parse(document.getElementById('scene').textContent);
  let data;
  try {
    data = await decodeFrames(document.getElementById('frames').textContent.trim(), scene0);
  } catch (e) {
    fail(`cannot read the recorded frames: ${e.message || e}`);
    return;
  }
  const n = scene0.frames;
  const channel = (name) => {
    const i = scene0.channels.indexOf(name);
    if (i < 0) throw new Error(`the page has no channel ${name}`);
    return data[i];
  };
  const time = channel('time');

  // ---- three.js scene -------------------------------------------------
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail(`this browser cannot draw WebGL: ${e.message || e}`);
    return;
  }
  const view = document.getElementById('view');
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  view.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xcfe3f2);
  scene.fog = new THREE.Fog(0xcfe3f2, 120, 260);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.1, 1000);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x6b5a3a, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(-30, 40, 60);
  scene.add(sun);

  // ground: a field with a 2 m grid (10 m lines bolder) painted on as a
  // texture (long grid lines crossing the near plane get lost in some
  // software renderers); it follows the camera target in whole 10 m
  // cells, so the lines stay put in the world
  const CELL = 10;
  const ground = new THREE.Group();
  const field = new THREE.Mesh(
    new THREE.PlaneGeometry(800, 800),
    new THREE.MeshStandardMaterial({ map: gridTexture(800 / CELL, renderer), roughness: 1 })
  );
  ground.add(field);
  ground.userData.kind = 'ground';
  scene.add(ground);

  const palette = [0x367c2b, 0xf2c200, 0xc8553d, 0x3d6fc8, 0x8e44ad, 0x16a085];
  const tireMaterial = new THREE.MeshStandardMaterial({ color: 0x222222, roughness: 0.9 });
  const rimMaterial = new THREE.MeshStandardMaterial({ color: 0xf2c200, roughness: 0.5 });
  const spokeMaterial = new THREE.MeshStandardMaterial({ color: 0x444444, roughness: 0.6 });
  const linkMaterial = new THREE.MeshStandardMaterial({ color: 0x555555, roughness: 0.4, metalness: 0.3 });
  const ballMaterial = new THREE.MeshStandardMaterial({ color: 0xd04020, roughness: 0.4 });
  const Y = new THREE.Vector3(0, 1, 0);

  const elements = scene0.elements.map((e, k) => {
    const body = new THREE.Mesh(
      new THREE.BoxGeometry(e.size[0], e.size[1], e.size[2]),
      new THREE.MeshStandardMaterial({ color: palette[k % palette.length], roughness: 0.6 })
    );
    body.userData = { kind: 'body', element: e.name };
    scene.add(body);
    const wheels = e.wheels.map((w) => makeWheel(e, w));
    return {
      spec: e,
      body,
      wheels,
      x: channel(`${e.name}.x`),
      y: channel(`${e.name}.y`),
      z: channel(`${e.name}.z`),
      roll: channel(`${e.name}.roll`),
      pitch: channel(`${e.name}.pitch`),
      yaw: channel(`${e.name}.yaw`),
      speed: channel(`${e.name}.speed`),
    };
  });

  function makeWheel(e, w) {
    const prefix = `${e.name}.wheel[${w.index}]`;
    const group = new THREE.Group();
    group.userData = { kind: 'wheel', element: e.name, index: w.index };
    // the tire: a cylinder about the axle (local y) whose vertices below the
    // ground are pressed onto it, so the deflection shows as a flat patch
    const geometry = new THREE.CylinderGeometry(w.radius, w.radius, w.width, 48, 1);
    const base = Float32Array.from(geometry.attributes.position.array);
    const tire = new THREE.Mesh(geometry, tireMaterial);
    group.add(tire);
    // rim and spokes turn with the wheel
    const spinner = new THREE.Group();
    spinner.add(new THREE.Mesh(new THREE.CylinderGeometry(0.55 * w.radius, 0.55 * w.radius, 1.04 * w.width, 32, 1), rimMaterial));
    for (let s = 0; s < 3; s++) {
      const spoke = new THREE.Mesh(new THREE.BoxGeometry(0.16 * w.radius, 1.08 * w.width, 1.05 * w.radius), spokeMaterial);
      spoke.rotation.y = (s * Math.PI) / 3;
      spinner.add(spoke);
    }
    group.add(spinner);
    scene.add(group);
    const omega = channel(`${prefix}.omega`);
    // spin angle: the trapezoidal integral of omega over the frames
    const angle = new Float64Array(n);
    for (let i = 1; i < n; i++) angle[i] = angle[i - 1] + 0.5 * (omega[i] + omega[i - 1]) * (time[i] - time[i - 1]);
    return {
      spec: w,
      group,
      tire,
      spinner,
      base,
      angle,
      x: channel(`${prefix}.x`),
      y: channel(`${prefix}.y`),
      z: channel(`${prefix}.z`),
      hub: channel(`${prefix}.hub_height`),
      steer: channel(`${prefix}.steer`),
      lastHub: NaN,
    };
  }

  const portChannels = (element, port) => ({
    x: channel(`${element}.${port}.x`),
    y: channel(`${element}.${port}.y`),
    z: channel(`${element}.${port}.z`),
  });
  const hinges = scene0.hinges.map((h) => {
    const ball = new THREE.Mesh(new THREE.SphereGeometry(0.09, 16, 12), ballMaterial);
    ball.userData = { kind: 'hinge', hinge: h.name };
    scene.add(ball);
    const ends = [h.from, h.to].map(([k, port]) => {
      const rod = new THREE.Mesh(new THREE.CylinderGeometry(0.05, 0.05, 1, 12, 1), linkMaterial);
      rod.userData = { kind: 'link', hinge: h.name };
      scene.add(rod);
      return { element: elements[k], port: portChannels(scene0.elements[k].name, port), rod };
    });
    const arrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, 0xd02020, 0.35, 0.2);
    arrow.userData = { kind: 'force', hinge: h.name };
    // drawn over the bodies: a hitch often sits under one
    for (const part of [arrow.line, arrow.cone]) {
      part.material.depthTest = false;
      part.material.transparent = true;
      part.material.opacity = 0.85;
      part.renderOrder = 10;
    }
    scene.add(arrow);
    return {
      spec: h,
      ball,
      ends,
      arrow,
      fx: channel(`${h.name}.Fx`),
      fy: channel(`${h.name}.Fy`),
      fz: channel(`${h.name}.Fz`),
    };
  });

  // ---- poses at a time --------------------------------------------------
  const lerp = (a, i, f) => (f > 0 ? a[i] + (a[i + 1] - a[i]) * f : a[i]);
  const tmpQ = new THREE.Quaternion();
  const euler = new THREE.Euler(0, 0, 0, 'ZYX');
  const steerQ = new THREE.Quaternion();
  const Z = new THREE.Vector3(0, 0, 1);
  const inverse = new THREE.Quaternion();

  let current = { i: 0, f: 0, t: time[0] };
  function locate(t) {
    if (t <= time[0]) return { i: 0, f: 0, t: time[0] };
    if (t >= time[n - 1]) return { i: n - 1, f: 0, t: time[n - 1] };
    let lo = 0;
    let hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (time[mid] <= t) lo = mid;
      else hi = mid;
    }
    return { i: lo, f: (t - time[lo]) / (time[lo + 1] - time[lo]), t };
  }

  function pose({ i, f }) {
    for (const e of elements) {
      e.body.position.set(lerp(e.x, i, f), lerp(e.y, i, f), lerp(e.z, i, f));
      euler.set(lerp(e.roll, i, f), lerp(e.pitch, i, f), lerp(e.yaw, i, f), 'ZYX');
      e.body.quaternion.setFromEuler(euler);
      for (const w of e.wheels) {
        w.group.position.set(lerp(w.x, i, f), lerp(w.y, i, f), lerp(w.z, i, f));
        steerQ.setFromAxisAngle(Z, lerp(w.steer, i, f));
        w.group.quaternion.copy(e.body.quaternion).multiply(steerQ);
        w.spinner.rotation.y = lerp(w.angle, i, f);
        flatten(w, lerp(w.hub, i, f));
      }
    }
    const at = (p) => new THREE.Vector3(lerp(p.x, i, f), lerp(p.y, i, f), lerp(p.z, i, f));
    for (const h of hinges) {
      // the ball at the `from` port
      const pa = at(h.ends[0].port);
      h.ball.position.copy(pa);
      for (const end of h.ends) link(end, at(end.port));
      // the force on the follower (the `to` port): minus the recorded one
      const force = new THREE.Vector3(-lerp(h.fx, i, f), -lerp(h.fy, i, f), -lerp(h.fz, i, f));
      const size = force.length();
      h.arrow.position.copy(pa);
      if (size > 1) {
        h.arrow.setDirection(force.clone().divideScalar(size));
        h.arrow.setLength(Math.max(0.4, size / FORCE_PER_METRE), 0.35, 0.2);
      }
      h.arrow.visible = showForces && size > 1;
    }
  }

  // the tire's vertices below the ground (hub_height under the hub) go onto it
  function flatten(w, hub) {
    if (Math.abs(hub - w.lastHub) < 1e-5) return;
    w.lastHub = hub;
    const p = w.tire.geometry.attributes.position;
    const out = p.array;
    for (let k = 0; k < out.length; k += 3) {
      out[k + 2] = Math.max(w.base[k + 2], -hub);
    }
    p.needsUpdate = true;
  }

  // a rod from the element's box to its port (nothing when the port is inside)
  function link(end, port) {
    const body = end.element.body;
    const size = end.element.spec.size;
    inverse.copy(body.quaternion).invert();
    const local = port.clone().sub(body.position).applyQuaternion(inverse);
    const edge = new THREE.Vector3(
      Math.max(-size[0] / 2, Math.min(size[0] / 2, local.x)),
      Math.max(-size[1] / 2, Math.min(size[1] / 2, local.y)),
      Math.max(-size[2] / 2, Math.min(size[2] / 2, local.z))
    )
      .applyQuaternion(body.quaternion)
      .add(body.position);
    const along = port.clone().sub(edge);
    const length = along.length();
    end.rod.visible = length > 0.02;
    if (!end.rod.visible) return;
    end.rod.position.copy(edge).addScaledVector(along, 0.5);
    end.rod.scale.set(1, length, 1);
    tmpQ.setFromUnitVectors(Y, along.divideScalar(length));
    end.rod.quaternion.copy(tmpQ);
  }

  // ---- camera -----------------------------------------------------------
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  const root = elements[scene0.root] || elements[0];
  let follow = true;
  let showForces = true;
  const FORCE_PER_METRE = 20e3; // N drawn per metre of arrow
  let followed = new THREE.Vector3();

  function homeView() {
    pose(current);
    const centre = new THREE.Vector3();
    for (const e of elements) centre.add(e.body.position);
    centre.divideScalar(elements.length);
    const yaw = lerp(root.yaw, current.i, current.f);
    const span = Math.max(12, ...elements.map((e) => e.body.position.distanceTo(centre) * 2 + e.spec.size[1]));
    const back = new THREE.Vector3(-0.9, 0.75, 0.55).multiplyScalar(span * 0.9);
    back.applyAxisAngle(new THREE.Vector3(0, 0, 1), yaw);
    controls.target.copy(centre);
    camera.position.copy(centre).add(back);
    controls.update();
    followed.copy(root.body.position);
  }

  function track() {
    const at = root.body.position;
    if (follow) {
      const d = at.clone().sub(followed);
      camera.position.add(d);
      controls.target.add(d);
      controls.update();
    }
    followed.copy(at);
    ground.position.set(Math.round(controls.target.x / CELL) * CELL, Math.round(controls.target.y / CELL) * CELL, 0);
  }

  // ---- page controls ------------------------------------------------------
  const ui = {
    play: document.getElementById('play'),
    slider: document.getElementById('slider'),
    rate: document.getElementById('rate'),
    follow: document.getElementById('follow'),
    forces: document.getElementById('forces'),
    home: document.getElementById('home'),
    clock: document.getElementById('clock'),
    readout: document.getElementById('readout'),
  };
  ui.slider.max = String(n - 1);
  let playing = false;
  let lastWall = null;
  // draw when something changed: while playing, after a camera move, a
  // slider move or a resize (an idle page costs nothing)
  let drawn = 0;
  let dirty = true;

  function setTime(t) {
    dirty = true;
    current = locate(t);
    pose(current);
    track();
    ui.slider.value = String(current.i);
    hud();
  }

  function hud() {
    const { i, f, t } = current;
    ui.clock.textContent = `t = ${t.toFixed(2)} s of ${time[n - 1].toFixed(2)} s`;
    const rows = elements.map((e) => `<tr><td><span class="swatch" style="background:#${e.body.material.color.getHexString()}"></span>${esc(e.spec.name)}</td><td>${lerp(e.speed, i, f).toFixed(2)} m/s</td></tr>`);
    for (const h of hinges) {
      const kn = (a) => (lerp(a, i, f) / 1e3).toFixed(1);
      rows.push(`<tr><td>${esc(h.spec.name)}</td><td>F = (${kn(h.fx)}, ${kn(h.fy)}, ${kn(h.fz)}) kN</td></tr>`);
    }
    ui.readout.innerHTML = rows.join('');
  }
  const esc = (s) => s.replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);

  function setPlaying(on) {
    playing = on;
    lastWall = null;
    ui.play.textContent = on ? '❚❚ pause' : '▶ play';
    if (on && current.t >= time[n - 1]) setTime(time[0]);
  }
  ui.play.addEventListener('click', () => setPlaying(!playing));
  ui.slider.addEventListener('input', () => {
    setPlaying(false);
    setTime(time[Number(ui.slider.value)]);
  });
  ui.follow.addEventListener('change', () => {
    follow = ui.follow.checked;
    followed.copy(root.body.position);
  });
  ui.forces.addEventListener('change', () => {
    showForces = ui.forces.checked;
    pose(current);
  });
  ui.home.addEventListener('click', homeView);
  window.addEventListener('keydown', (e) => {
    if (e.key === ' ' && e.target === document.body) {
      e.preventDefault();
      setPlaying(!playing);
    }
  });

  function resize() {
    const w = view.clientWidth;
    const h = view.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    dirty = true;
  }
  window.addEventListener('resize', resize);
  resize();

  controls.addEventListener('change', () => {
    dirty = true;
  });
  function render() {
    renderer.render(scene, camera);
    drawn++;
    dirty = false;
  }

  function tick(wall) {
    if (playing) {
      if (lastWall !== null) {
        const t = current.t + ((wall - lastWall) / 1000) * Number(ui.rate.value);
        setTime(Math.min(t, time[n - 1]));
        if (t >= time[n - 1]) setPlaying(false);
      }
      lastWall = wall;
      dirty = true;
    }
    if (dirty) render();
    requestAnimationFrame(tick);
  }

  setTime(time[0]);
  homeView();
  hud();
  render();
  requestAnimationFrame(tick);

  // for tests and the console: the scene and a way to drive it
  window.playback = {
    scene,
    frames: n,
    times: time,
    elements: elements.map((e) => e.spec.name),
    count: (kind) => {
      let k = 0;
      scene.traverse((o) => {
        if (o.userData.kind === kind) k++;
      });
      return k;
    },
    bodyPosition: (name) => {
      const e = elements.find((x) => x.spec.name === name);
      return e ? e.body.position.toArray() : null;
    },
    setTime: (t) => {
      setPlaying(false);
      setTime(t);
      render();
    },
    setFrame: (i) => {
      setPlaying(false);
      setTime(time[i]);
      render();
    },
    home: () => {
      homeView();
      render();
    },
    // camera at `position` looking at `target` (world, m), follow on or off
    view: (position, target, following = follow) => {
      camera.position.fromArray(position);
      controls.target.fromArray(target);
      controls.update();
      follow = following;
      ui.follow.checked = following;
      followed.copy(root.body.position);
      track();
      render();
    },
    camera: () => camera.position.toArray(),
    target: () => controls.target.toArray(),
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    drawn: () => drawn,
    // wait until the GPU (or the software renderer) has drawn everything
    finish: () => renderer.getContext().finish(),
    time: () => current.t,
  };
  document.body.dataset.ready = 'true';
})();

// one 10 m cell of the field: soil colour, a line every 2 m, a bolder one at 10 m
function gridTexture(repeat, renderer) {
  const px = 512;
  const c = document.createElement('canvas');
  c.width = c.height = px;
  const g = c.getContext('2d');
  g.fillStyle = '#a8946a';
  g.fillRect(0, 0, px, px);
  g.strokeStyle = '#6e5e40';
  g.lineWidth = 2;
  for (let k = 1; k < 5; k++) {
    const at = (k * px) / 5;
    g.beginPath();
    g.moveTo(at, 0);
    g.lineTo(at, px);
    g.moveTo(0, at);
    g.lineTo(px, at);
    g.stroke();
  }
  g.strokeStyle = '#4a3e28';
  g.lineWidth = 6;
  g.strokeRect(0, 0, px, px);
  const texture = new THREE.CanvasTexture(c);
  texture.wrapS = texture.wrapT = THREE.RepeatWrapping;
  texture.repeat.set(repeat, repeat);
  texture.anisotropy = Math.min(4, renderer.capabilities.getMaxAnisotropy());
  texture.colorSpace = THREE.SRGBColorSpace;
  return texture;
}

// base64 -> zlib inflate -> int32 deltas -> values, one Float64Array per channel
async function decodeFrames(text, meta) {
  const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
  const raw = new Int32Array(await new Response(stream).arrayBuffer());
  const n = meta.frames;
  if (raw.length !== n * meta.channels.length) {
    throw new Error(`${raw.length} numbers for ${meta.channels.length} channels x ${n} frames`);
  }
  return meta.channels.map((_, c) => {
    const out = new Float64Array(n);
    const scale = meta.scales[c];
    let acc = 0;
    for (let i = 0; i < n; i++) {
      acc += raw[c * n + i];
      out[i] = acc * scale;
    }
    return out;
  });
}

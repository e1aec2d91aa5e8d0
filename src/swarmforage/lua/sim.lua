-- The V-REP 3.6 child-script API (`sim`) for one e-puck, backed by swarmforage's world.
--
-- swarmforage.lua.api runs this file in each robot's own Lua state (LuaJIT, Lua 5.1), after
-- sandbox.lua and before the robot's script, with one argument: a config table (constants of
-- the scene, callbacks into Python, and sandbox.lua's box, whose `env` is the script's global
-- table). It returns the driver that Python calls once per simulation step. Sensor data
-- arrive with each step as a flat array (8 proximity readings, then 7 values per blob), so
-- a step costs one call from Python into Lua and the API itself runs in Lua. Errors raised
-- here use level 2 (or 3 from helpers) so that they name the script's own file and line.

local cfg = ...
local box = cfg.box
local ENV = box.env  -- the script's globals: the API goes there
local floor, format, match, sub = math.floor, string.format, string.match, string.sub
local pcall, tostring = box.pcall, tostring  -- pcall: the driver's own, never re-raising

-- Python's callbacks, called so that a Python exception never reaches the script as an
-- object (it would lead to Python's internals): sim.lua checks their arguments, so a failure
-- is Python being interrupted, and the step stops (Python keeps any other exception).
local py = {}
local function from_python(ok, ...)
  if not ok then box.interrupt() end
  return ...
end
for name, f in pairs(cfg.py) do
  py[name] = function(...) return from_python(pcall(f, ...)) end
end
-- print and status bar lines longer than this are cut (the log is kept in Python).
local LOG_CHARS = cfg.log_chars

local RES = cfg.resolution
local FIRST, STRIDE, ROBOTS, OWN = cfg.first_handle, cfg.stride, cfg.robots, cfg.robot
local KIND, ARG, NAMES = cfg.kinds, cfg.args, cfg.names
local STATE = cfg.constants
local N_PROX, PER_BLOB = 8, 7
-- Colour codes of swarmforage.camera.spec (none, red, green, blue) as V-REP pixel colours.
local COLOURS = {[0] = {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}

local now, state = 0, nil  -- state is nil until the first step
local own = {}            -- this step's sensor data of the script's own robot
local foreign = {}        -- other robots' data fetched this step, by robot index
local command = {}        -- wheel targets set this step: command[1] left, command[2] right
local thread = nil

local sim = {}
ENV.sim = sim

-- Handles ----------------------------------------------------------------------------------
local function suffix(robot)
  if robot == 0 then return '' end
  return '#' .. (robot - 1)
end

local function object(h, fname, want, what)
  if type(h) ~= 'number' then error(fname .. ': the handle must be a number', 3) end
  local rel = h - FIRST
  local robot, index = floor(rel / STRIDE), rel % STRIDE
  if rel < 0 or h ~= floor(h) or robot >= ROBOTS or KIND[index] == nil then
    error(format('%s: object does not exist (handle %s)', fname, tostring(h)), 3)
  end
  if want and KIND[index] ~= want then
    error(format('%s: %s is not a %s', fname, NAMES[index] .. suffix(robot), what), 3)
  end
  return robot, ARG[index], index
end

local function data_of(robot)
  if robot == OWN then return own end
  if foreign[robot] == nil then foreign[robot] = py.foreign(robot) end
  return foreign[robot]
end

function sim.getObjectHandle(name)
  if type(name) ~= 'string' then error('sim.getObjectHandle: the name must be a string', 2) end
  local h = py.handle(name)
  if h < 0 then
    error(format("sim.getObjectHandle: object '%s' does not exist (this script's robot is " ..
                 "'ePuck%s'; the e-puck's objects are %s, with #0, #1, ... for the 2nd, " ..
                 "3rd, ... robot)", name, suffix(OWN), cfg.names_text), 2)
  end
  return h
end

function sim.getObjectName(h)
  local robot, _, index = object(h, 'sim.getObjectName')
  return NAMES[index] .. suffix(robot)
end

function sim.getObjectSizeFactor(h)
  object(h, 'sim.getObjectSizeFactor')
  return 1
end

-- Sensors ----------------------------------------------------------------------------------
function sim.readProximitySensor(h)
  local robot, sensor = object(h, 'sim.readProximitySensor', 'proximity', 'proximity sensor')
  local d = data_of(robot)[sensor]
  if d < 0 then return 0 end  -- Python sends -1 for 'nothing detected'
  -- Only the distance is modelled: the point is put on the sensor's axis (its z axis).
  return 1, d, {0, 0, d}, -1, {0, 0, -1}
end

local function blob_count(d) return (#d - N_PROX) / PER_BLOB end

local function blob_packet(d)
  local n = blob_count(d)
  local packet = {n, 6}
  for k = 0, n - 1 do
    for f = 1, 6 do packet[2 + 6 * k + f] = d[N_PROX + PER_BLOB * k + f] end
  end
  return packet
end

-- V-REP's default packet: min, max and mean of {intensity, red, green, blue, depth} over the
-- filtered image, which is black except for the blobs (depth is not modelled: 1 = far plane).
local function image_stats(d)
  local high, mean = {0, 0, 0}, {0, 0, 0}
  for k = 0, blob_count(d) - 1 do
    local o = N_PROX + PER_BLOB * k
    local c = COLOURS[d[o + 7]]
    for ch = 1, 3 do
      high[ch] = math.max(high[ch], c[ch])
      mean[ch] = math.min(1, mean[ch] + d[o + 1] * c[ch])
    end
  end
  local function intensity(c) return (c[1] + c[2] + c[3]) / 3 end
  return {0, 0, 0, 0, 1,
          intensity(high), high[1], high[2], high[3], 1,
          intensity(mean), mean[1], mean[2], mean[3], 1}
end

local function camera_packets(d)
  return blob_count(d) > 0 and 1 or 0, image_stats(d), blob_packet(d)
end

-- The camera is sensed every step, so handling it explicitly returns the same packets.
function sim.handleVisionSensor(h)
  return camera_packets(data_of(object(h, 'sim.handleVisionSensor', 'vision', 'vision sensor')))
end

function sim.readVisionSensor(h)
  return camera_packets(data_of(object(h, 'sim.readVisionSensor', 'vision', 'vision sensor')))
end

function sim.getVisionSensorResolution(h)
  object(h, 'sim.getVisionSensorResolution', 'vision', 'vision sensor')
  return {RES, RES}
end

local function pixel(v) return math.max(0, math.min(RES - 1, floor(v))) end

-- The colour of pixel (i, j) (0-based, j = 0 at the bottom): the blob whose centroid lies in
-- it, else a blob whose bounding box covers it (largest first), else black.
local function pixel_colour(d, i, j)
  local n = blob_count(d)
  for k = 0, n - 1 do
    local o = N_PROX + PER_BLOB * k
    if pixel(d[o + 3] * RES) == i and pixel(d[o + 4] * RES) == j then return COLOURS[d[o + 7]] end
  end
  local u, v = (i + 0.5) / RES, (j + 0.5) / RES
  for k = 0, n - 1 do
    local o = N_PROX + PER_BLOB * k
    if math.abs(u - d[o + 3]) <= d[o + 5] / 2 and math.abs(v - d[o + 4]) <= d[o + 6] / 2 then
      return COLOURS[d[o + 7]]
    end
  end
  return COLOURS[0]
end

function sim.getVisionSensorImage(h, posX, posY, sizeX, sizeY)
  local d = data_of(object(h, 'sim.getVisionSensorImage', 'vision', 'vision sensor'))
  posX, posY, sizeX, sizeY = posX or 0, posY or 0, sizeX or 0, sizeY or 0
  if sizeX == 0 and sizeY == 0 then posX, posY, sizeX, sizeY = 0, 0, RES, RES end
  local image, n = {}, 0
  for j = 0, floor(sizeY) - 1 do
    for i = 0, floor(sizeX) - 1 do
      local c = pixel_colour(d, pixel(posX + i), pixel(posY + j))
      image[n + 1], image[n + 2], image[n + 3] = c[1], c[2], c[3]
      n = n + 3
    end
  end
  return image
end

-- Actuators --------------------------------------------------------------------------------
function sim.setJointTargetVelocity(h, velocity)
  local robot, side = object(h, 'sim.setJointTargetVelocity', 'joint', 'joint')
  if type(velocity) ~= 'number' then
    error('sim.setJointTargetVelocity: the velocity must be a number', 2)
  end
  if robot == OWN then command[side] = velocity else py.foreign_wheel(robot, side, velocity) end
  return 1
end

-- Simulation and threads -------------------------------------------------------------------
function sim.getSimulationTime() return now end
function sim.getSimulationTimeStep() return cfg.dt end
function sim.getSimulationState() return state or STATE.simulation_advancing_firstafterstop end

local running, yield = coroutine.running, box.yield
function sim.switchThread()
  if thread == nil or running() ~= thread then
    error('sim.switchThread: can only be called from a threaded script', 2)
  end
  yield()
  return 1
end

-- Accepted for compatibility: the thread switches only at sim.switchThread() (see docs).
function sim.setThreadSwitchTiming(ms) return 1 end
function sim.setThreadAutomaticSwitch(automatic) return 1 end

-- Output -----------------------------------------------------------------------------------
local function log(text) py.log(sub(text, 1, LOG_CHARS)) end

function sim.addStatusbarMessage(message)
  log(tostring(message))
  return 1
end

local concat = table.concat
function ENV.print(...)
  local parts = {}
  for i = 1, select('#', ...) do parts[i] = tostring((select(i, ...))) end
  log(concat(parts, '\t'))
end

-- Constants, old names and the unsupported-call error -----------------------------------------
local supported = {}
for name in pairs(sim) do supported[#supported + 1] = 'sim.' .. name end
table.sort(supported)
local supported_text = table.concat(supported, ', ')

for name, value in pairs(STATE) do sim[name] = value end
for name, f in pairs(sim) do
  if type(f) == 'function' then
    ENV['sim' .. name:sub(1, 1):upper() .. name:sub(2)] = f  -- simGetObjectHandle (V-REP < 3.5)
  else
    ENV['sim_' .. name] = f                                   -- sim_simulation_advancing_running
  end
end

setmetatable(sim, {__metatable = false, __index = function(_, key)
  error(format('sim.%s is not supported by swarmforage (supported: %s)', tostring(key),
               supported_text), 2)
end})
local REFUSED = not cfg.trusted and box.REFUSED_GLOBALS or {}
setmetatable(ENV, {__metatable = false, __index = function(_, key)
  if type(key) ~= 'string' then return nil end
  if REFUSED[key] then error(box.refusal(key), 2) end
  if key ~= 'sim_call_type' and (match(key, '^sim%u') or match(key, '^sim_')) then
    error(format('%s is not supported by swarmforage (supported: %s)', key, supported_text), 2)
  end
end})

-- Determinism: a per-state random generator and simulated clocks ----------------------------
-- MRG32k3a (L'Ecuyer 1999) in exact double arithmetic, so it runs the same in every Lua state
-- on every platform; seeded by Python from the trial's seed and the robot's index.
local M1, M2 = 4294967087, 4294944443
local s10, s11, s12, s20, s21, s22

local function reseed(a, b, c, d, e, f) s10, s11, s12, s20, s21, s22 = a, b, c, d, e, f end

local function uniform()
  local p1 = 1403580 * s11 - 810728 * s10
  p1 = p1 - floor(p1 / M1) * M1
  if p1 < 0 then p1 = p1 + M1 end
  s10, s11, s12 = s11, s12, p1
  local p2 = 527612 * s22 - 1370589 * s20
  p2 = p2 - floor(p2 / M2) * M2
  if p2 < 0 then p2 = p2 + M2 end
  s20, s21, s22 = s21, s22, p2
  if p1 > p2 then return (p1 - p2) / (M1 + 1) end
  return (p1 - p2 + M1) / (M1 + 1)
end

reseed(unpack(cfg.seed))

local math_, os_ = ENV.math, ENV.os
function math_.random(m, n)  -- Lua 5.1's contract: [0, 1), [1, m] or [m, n]
  local u = uniform()
  if m == nil then return u end
  if n == nil then m, n = 1, m end
  m, n = floor(m), floor(n)
  if m > n then error("bad argument to 'random' (interval is empty)", 2) end
  return m + floor(u * (n - m + 1))
end

local huge = math.huge
function math_.randomseed(x)
  local seed = tonumber(x)
  if x ~= nil and (seed == nil or seed ~= seed or seed == huge or seed == -huge) then
    error("bad argument #1 to 'randomseed' (a finite number expected)", 2)
  end
  reseed(py.seed(seed))
end

local real_time, real_date = box.time, box.date
local function time(t) if t == nil then return floor(now) end return real_time(t) end
os_.time = time
function os_.clock() return now end
function os_.date(fmt, t) return real_date(fmt, t or time()) end
function os_.exit()
  error('os.exit is not supported by swarmforage (it would end the whole run)', 2)
end

-- The driver: script styles, instruction budget, steps ---------------------------------------
local driver, chunk, style = {}, nil, nil
local ended = false

-- An error value as text: a script's error object may have a __tostring that fails or runs
-- away, and nothing of the script may run outside a protected call.
local function text(e)
  local ok, s = pcall(tostring, e)
  if ok and type(s) == 'string' then return s end
  return '(an error object whose __tostring failed)'
end

local function failure(message, traceback) return 2, nil, nil, text(message), traceback end

local traceback, xpcall = box.traceback, box.xpcall
-- Lua 5.1 calls no handler for a memory error, hence the error itself as the fallback.
local function protected(f)
  local report
  local ok, err = xpcall(f, function(e) report = {e, traceback(text(e), 2)} end)
  if not ok then return report or {err, ''} end
end

-- One phase of a non-threaded script: a sysCall_* function, or the whole chunk with
-- sim_call_type set (V-REP 3.1-3.4 'sim_childscriptcall_*' scripts).
local function phase(callback, call_type)
  return protected(function()
    if style == 'call-type' then
      ENV.sim_call_type = call_type
      chunk()
    else
      local f = rawget(ENV, callback)
      if f then f() end
    end
  end)
end

-- The controller has compiled the script once already (api.compile_error); text only.
function driver.load(source, chunkname, script_style)
  chunk, style = assert(box.load(source, chunkname)), script_style
end

local co_status = coroutine.status
local function resume()
  local ok, err = box.resume(thread)
  if not ok then return failure(err, traceback(thread, text(err))) end
  if co_status(thread) == 'dead' then ended = true end
end

local function run_step(first)
  if style == 'threaded' then
    if first then
      thread = box.create(function()
        chunk()
        local main = rawget(ENV, 'sysCall_threadmain')
        if main then main() end
      end)
    end
    return resume()
  end
  local report
  if first then
    report = (style ~= 'call-type' and protected(chunk))
             or phase('sysCall_init', STATE.childscriptcall_initialization)
  else
    report = phase('sysCall_sensing', STATE.childscriptcall_sensing)
  end
  report = report or phase('sysCall_actuation', STATE.childscriptcall_actuation)
  if report then return failure(report[1], report[2]) end
end

-- A step's result as Python reads it: Ctrl-C (status 3) wins over what the step returned.
local function ended_step(status, left, right, message, traceback)
  if box.end_step() then return 3, nil, nil, box.INTERRUPTED, '' end
  return status, left, right, message, traceback
end

-- Called by Python every step with the time and the robot's sensor data;
-- returns status (0 running, 1 ended, 2 error, 3 interrupted), left and right targets set
-- this step (or nil), and for an error its message and traceback.
function driver.step(t, ...)
  local first = state == nil
  now = t
  state = first and STATE.simulation_advancing_firstafterstop
          or STATE.simulation_advancing_running
  own, foreign, command = {...}, {}, {}
  if ended then return 1, nil, nil, nil, nil end
  box.begin_step()
  local status, _, _, message, traceback = run_step(first)
  if status then return ended_step(status, nil, nil, message, traceback) end
  return ended_step(ended and 1 or 0, command[1], command[2], nil, nil)
end

-- Called once when the run ends: a threaded script sees simulation_advancing_abouttostop
-- for one more resume; then sysCall_cleanup (or the cleanup call type) runs.
function driver.finish()
  state = STATE.simulation_advancing_abouttostop
  box.begin_step()
  if style == 'threaded' then
    if thread and not ended then
      local status, _, _, message, traceback = resume()
      if status then return ended_step(status, nil, nil, message, traceback) end
    end
  end
  local report = phase('sysCall_cleanup', STATE.childscriptcall_cleanup)
  if report then return ended_step(failure(report[1], report[2])) end
  return ended_step(1, nil, nil, nil, nil)
end

return driver

-- The limits and the environment of one robot's child script (docs/lua.md, "Sandbox and
-- limits").
--
-- swarmforage.lua.api runs this file first in each robot's Lua state (LuaJIT 2.1, JIT off),
-- with one argument: {trusted, max_instructions, hook_every, tick} and the lists of
-- swarmforage.lua.sandbox (what is refused; lua-check reads the same lists). It returns the
-- box that sim.lua fills with the sim API: the script's global table (env), the driver's own
-- protected calls, and the per-step budget. The script never sees this file's locals.
--
-- Limits: a count hook every `hook_every` instructions charges the step's budget and calls
-- Python (`tick`) so that a pending Ctrl-C surfaces. Once the budget is spent or Ctrl-C is
-- seen, the step is 'stopped': every later hook raises again, and the script's pcall, xpcall
-- and coroutine.resume re-raise, so a script cannot catch its way past the limit.
-- Sandboxed (the default), the script's globals are a fresh table holding only what a V-REP
-- e-puck script needs; the real globals lose files, processes, native code, the debug library
-- and the JIT compiler, so nothing reachable leads to them or to Python.

local cfg = ...
if jit then jit.off() end  -- compiled traces would skip the count hook
local sethook, traceback = debug.sethook, debug.traceback
local raw_pcall, raw_xpcall, raw_load = pcall, xpcall, load
local create, resume, yield = coroutine.create, coroutine.resume, coroutine.yield
local error, format = error, string.format
local pairs, setmetatable, tostring = pairs, setmetatable, tostring
local tick = cfg.tick

local box = {}
box.time, box.date = os.time, os.date  -- the real clocks, for sim.lua's simulated ones
local TRUSTED_HINT = cfg.trusted_hint

-- A set of the names in a list of the config.
local function set(list)
  local s = {}
  for i = 1, #list do s[list[i]] = true end
  return s
end

-- Instruction budget and Ctrl-C -----------------------------------------------------------
local BUDGET = cfg.max_instructions / cfg.hook_every
local budget, stopped = BUDGET, nil  -- stopped: the error that ends this step, once raised
local active = false                 -- whether a step of the script is running

-- The marker Python turns back into KeyboardInterrupt (api.RobotScript).
box.INTERRUPTED = 'swarmforage: interrupted (Ctrl-C)'

local function count_hook()
  if not active then return end  -- the driver's own code between steps
  if stopped == nil then
    budget = budget - 1
    if not raw_pcall(tick) then
      stopped = box.INTERRUPTED
    elseif budget < 0 then
      stopped = format('the script ran more than %d Lua instructions in one simulation ' ..
                       'step without giving control back (sim.switchThread() in a ' ..
                       'threaded script); controller.options.max_instructions sets the limit',
                       cfg.max_instructions)
    else
      return
    end
  end
  error(stopped, 2)
end
sethook(count_hook, '', cfg.hook_every)  -- LuaJIT: one hook for every coroutine

-- A step of the script begins: a fresh budget.
function box.begin_step()
  budget, stopped, active = BUDGET, nil, true
end

-- The step is over (the driver has its result): no more counting until the next one.
-- Returns whether Ctrl-C (or a failing Python callback) stopped it.
function box.end_step()
  active = false
  return stopped == box.INTERRUPTED
end

-- Stop the step as interrupted: a call into Python failed, which on the arguments sim.lua
-- checks means Python was interrupted (Python itself keeps any other exception).
function box.interrupt()
  stopped = box.INTERRUPTED
  error(stopped, 0)
end

-- After a protected call of the script's: a stopped step goes on unwinding.
local function guard(...)
  if stopped ~= nil then error(stopped, 0) end
  return ...
end

local function pcall_(f, ...) return guard(raw_pcall(f, ...)) end
local function xpcall_(f, handler, ...) return guard(raw_xpcall(f, handler, ...)) end
local function resume_(co, ...) return guard(resume(co, ...)) end

-- The driver's own protected calls (not re-raised: it ends the step with the report).
box.pcall, box.xpcall = raw_pcall, raw_xpcall

-- The script's environment ------------------------------------------------------------------
local function copy(t)
  local c = {}
  for k, v in pairs(t) do c[k] = v end
  return c
end

local function refusal(name)
  return format('%s is refused by swarmforage\'s Lua sandbox (scripts may not reach files, ' ..
                'processes, native code or the interpreter); %s', name, TRUSTED_HINT)
end
box.refusal = refusal

-- A library table whose refused fields raise when read (`prefix` names the table).
local function guarded(t, prefix, refused)
  return setmetatable(t, {__metatable = false, __index = function(_, key)
    if refused[key] then error(refusal(prefix .. '.' .. tostring(key)), 2) end
  end})
end

local REFUSED_GLOBALS = set(cfg.refused_globals)
box.REFUSED_GLOBALS = REFUSED_GLOBALS

local function refuse_all_but(allowed, t)
  local refused = {}
  for k in pairs(t) do if not allowed[k] then refused[k] = true end end
  return refused
end

local GC_OPTIONS = set(cfg.gc_options)

local function sandbox()
  local env = {}
  for _, name in pairs({'assert', 'error', 'ipairs', 'next', 'pairs', 'select', 'tonumber',
                        'tostring', 'type', 'unpack', 'rawequal', 'rawget', 'rawset',
                        'setmetatable', 'getmetatable', '_VERSION'}) do
    env[name] = _G[name]
  end
  env._G = env
  env.pcall, env.xpcall = pcall_, xpcall_

  -- Text chunks only (a binary chunk is unchecked bytecode), in the script's globals
  -- unless the script names another table.
  local function load_(chunk, name, mode, chunk_env)
    if mode ~= nil and mode ~= 't' then
      error(refusal(format("load with mode '%s' (binary chunks)", tostring(mode))), 2)
    end
    return raw_load(chunk, name, 't', chunk_env == nil and env or chunk_env)
  end
  env.load = load_
  env.loadstring = function(s, name) return load_(s, name) end

  env.collectgarbage = function(option, ...)
    option = option or 'collect'
    if not GC_OPTIONS[option] then
      error(refusal(format("collectgarbage('%s')", tostring(option))), 2)
    end
    return collectgarbage(option, ...)
  end

  env.math, env.table, env.bit = copy(math), copy(table), copy(bit)
  local string_, string_refused = copy(string), set(cfg.string_refused)
  for name in pairs(string_refused) do string_[name], string[name] = nil, nil end
  env.string = guarded(string_, 'string', string_refused)
  -- ("").rep works as in Lua; the script sees a read-only stand-in for the string metatable.
  local string_meta = getmetatable('')
  string_meta.__index = env.string
  string_meta.__metatable = setmetatable({}, {
    __metatable = false, __index = {__index = env.string},
    __newindex = function() error('the string metatable cannot be changed', 2) end})

  local coroutine_ = copy(coroutine)
  coroutine_.resume = resume_
  local function unwrap(ok, ...)
    if not ok then error((...), 0) end
    return ...
  end
  coroutine_.wrap = function(f)
    local co = create(f)
    return function(...) return unwrap(resume_(co, ...)) end
  end
  env.coroutine = coroutine_

  local os_ = {}  -- sim.lua adds the simulated clocks and the os.exit message
  env.os = guarded(os_, 'os', refuse_all_but(set(cfg.os_kept), os))
  local debug_kept = set(cfg.debug_kept)
  local debug_ = {}
  for name in pairs(debug_kept) do debug_[name] = debug[name] end
  env.debug = guarded(debug_, 'debug', refuse_all_but(debug_kept, debug))

  -- The real globals lose what the script must not reach even through a bug of this file
  -- (sim.lua keeps the clocks it needs as box.time and box.date).
  local loaded = package.loaded
  for name in pairs(REFUSED_GLOBALS) do _G[name], loaded[name] = nil, nil end
  _G.debug, _G.os, loaded.debug, loaded.os = nil, nil, nil, nil
  return env
end

if cfg.trusted then
  -- The full library, as before; only the guarded protected calls (the budget still stops
  -- a step, unless the script switches the hook off itself).
  box.env = _G
  pcall, xpcall, coroutine.resume = pcall_, xpcall_, resume_
else
  box.env = sandbox()
end
box.load = function(source, chunkname) return raw_load(source, chunkname, 't', box.env) end
box.traceback, box.create, box.resume, box.yield = traceback, create, resume, yield
return box

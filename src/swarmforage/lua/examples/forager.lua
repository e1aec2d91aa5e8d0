-- A small e-puck forager, written as a V-REP 3.6 threaded child script (docs/lua.md).
-- It avoids what its proximity sensors see, steers to the biggest green blob its camera
-- sees, and otherwise wanders with random turns. It uses only the sim calls swarmforage
-- supports (check with: swarmforage lua-check forager.lua) and runs unchanged in V-REP.

sim.setThreadAutomaticSwitch(false)
math.randomseed(os.time()) -- swarmforage: simulated time, the generator is per robot

leftMotor = sim.getObjectHandle('ePuck_leftJoint')   -- this robot's joint: in the script
rightMotor = sim.getObjectHandle('ePuck_rightJoint') -- of ePuck#2 this is ePuck_leftJoint#2
camera = sim.getObjectHandle('ePuck_camera')
sensors = {}
for i = 1, 8 do sensors[i] = sim.getObjectHandle('ePuck_proxSensor' .. i) end

CRUISE = 5.0       -- wheel speed [rad/s] when nothing is in the way
TURN_GAIN = 4.0    -- wheel speed difference per unit of steering
SIDE = {1, 1, 1, -1, -1, -1, 0, 0} -- sensors 1-3 look left, 4-6 right, 7-8 back

-- Steering away from obstacles: > 0 turns right (obstacle on the left).
function avoidance()
  local steer = 0
  for i = 1, 8 do
    local result, distance = sim.readProximitySensor(sensors[i])
    if result > 0 then steer = steer + SIDE[i] * (1 - distance / 0.05) end
  end
  return steer
end

-- Steering to the biggest green blob, or nil if none: > 0 turns right.
function greenBlob()
  local result, stats, blobs = sim.readVisionSensor(camera)
  local resolution = sim.getVisionSensorResolution(camera)
  local best, bestSize = nil, 0
  for i = 1, blobs[1] do
    local base = 2 + (i - 1) * blobs[2]
    local size, x, y = blobs[base + 1], blobs[base + 3], blobs[base + 4]
    local rgb = sim.getVisionSensorImage(camera, resolution[1] * x, resolution[2] * y, 1, 1)
    if rgb[2] > rgb[1] and rgb[2] > rgb[3] and size > bestSize then
      best, bestSize = x, size
    end
  end
  if best then return 2 * (best - 0.5) end
end

wander, nextTurn = 0, 0
while sim.getSimulationState() ~= sim.simulation_advancing_abouttostop do
  local t = sim.getSimulationTime()
  local steer = avoidance()
  if steer == 0 then
    steer = greenBlob()
    if steer == nil then
      if t >= nextTurn then -- a new random heading change every 1-3 s
        wander, nextTurn = math.random() - 0.5, t + 1 + 2 * math.random()
      end
      steer = wander
    end
  end
  sim.setJointTargetVelocity(leftMotor, CRUISE + TURN_GAIN * steer)
  sim.setJointTargetVelocity(rightMotor, CRUISE - TURN_GAIN * steer)
  if math.floor(t / 10) ~= math.floor((t - sim.getSimulationTimeStep()) / 10) then
    print(string.format('t = %.0f s, steering %.2f', t, steer))
  end
  sim.switchThread()
end

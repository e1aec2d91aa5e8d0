-- Loma Marconi (2019), "Simple Foraging and Random Aggregation Strategy for swarm robotics
-- without communication": the e-puck child script of the paper's appendix, rewritten for
-- swarmforage's sim API and kept as close to the listing as the notes below allow.
-- It is a threaded V-REP 3.6 child script: attach it to every ePuck (scenario key
-- controller.options.script) and it runs unchanged in V-REP too.
--
-- Where the paper's text and its appendix code differ, the switches below choose; their
-- defaults are the text's, as are the defaults of swarmforage's Python controller
-- (controllers/marconi.py), except WHEEL_EQUATIONS (see there). Quirks of the listing kept
-- or fixed, by appendix line:
--   10     math.randomseed(os.time()): under swarmforage os.time() is simulated time and the
--          generator is per robot and seeded from the trial, so trials replay exactly.
--   38-40  colorDetect returned the global 'color' left over from an earlier blob when no
--          channel is strictly largest; here such a pixel has no colour (as in Python).
--   82     the listing resets ePuckPosX twice and never ePuckPosY; here ePuckPosY is reset
--          (the author's published script does so).
--   158    alphaC is +-90 deg exactly when no green blob was seen: atan((0-0.5)/(0-0)).
--   228    the per-step print of the state is left out (it only logs, and costs time).

AGGREGATION_REBOUND = 'paper' -- paper: Table I, an obstacle drives alphaR while aggregating
                              -- code: lines 203-211, only the e-puck angle drives
RANDOM_TURN = 'paper'         -- paper: eq. 5, alpha*w; code: lines 159, 206, 2*alpha*w
EPUCK_MEMORY = 'paper'        -- paper: an e-puck counts as seen only while seen
                              -- code: lines 109, 208, flagEPuck is never cleared
WHEEL_EQUATIONS = 'code'      -- code: lines 215-216, the left wheel gets +omega*L

sim.setThreadAutomaticSwitch(false) -- manually switch the thread (line 7)

math.randomseed(os.time())
math.random(); math.random(); math.random()

-- global constants
T = 200 -- sample period [ms]
pi = math.pi

-- Bubble Rebound algorithm constants
N = 6; alpha0 = pi / N

alphaR = 0 -- [rad]
omega = 0  -- [rad/s]

-- e-puck constants
maxWheelVel = 6.24 -- max angular wheel speed [rad/s]
maxVx = 0.127      -- max robot linear velocity [m/s]
L = 0.051          -- distance between the wheels [m]
D = 0.041          -- wheel diameter [m]
R = D / 2          -- wheel radius [m]

timeSimul = 60 -- time simulation threshold [s]

if RANDOM_TURN == 'paper' then randomGain = 1 else randomGain = 2 end

-- Colour of a blob: the largest channel of the pixel at its centroid (lines 36-42)
function colorDetect(idx, blobPosX, blobPosY)
  local blobCol = sim.getVisionSensorImage(ePuckCam, resu[1] * blobPosX[idx],
                                           resu[2] * blobPosY[idx], 1, 1)
  local color = nil
  if (blobCol[1] > blobCol[2]) and (blobCol[1] > blobCol[3]) then color = 'R' end
  if (blobCol[2] > blobCol[1]) and (blobCol[2] > blobCol[3]) then color = 'G' end
  if (blobCol[3] > blobCol[1]) and (blobCol[3] > blobCol[2]) then color = 'B' end
  return color
end

-- Biggest blob (lines 45-53)
function bigBlob(blobSize)
  local maxVal, idx = -math.huge
  for k, v in pairs(blobSize) do
    if v > maxVal then
      maxVal, idx = v, k
    end
  end
  return idx
end

-- The e-puck's principal control script. It is threaded (line 57)
threadFunction = function()
  while sim.getSimulationState() ~= sim.simulation_advancing_abouttostop do
    t = sim.getSimulationTime()

    sim.handleVisionSensor(ePuckCam)
    result, t0, t1 = sim.readVisionSensor(ePuckCam)
    resu = sim.getVisionSensorResolution(ePuckCam)

    -- t1[1] = blob count, t1[2] = values per blob, then size, orientation, x, y, width,
    -- height of each blob (lines 68-73)
    p0 = {0.5, 0} -- robot position in the 2D image
    blobSize = {0}; blobOrientation = {0}
    blobPos = {0}; blobPosX = {0}; blobPosY = {0}
    blobBoxDimensions = {0}
    blobColor = {0}
    blobRedSize = {0}; blobRedPosX = {0}; blobRedPosY = {0}
    blobGreenSize = {0}; blobGreenPosX = {0}; blobGreenPosY = {0}
    ePuckOrientation = {0}; ePuckSize = {0}; ePuckPos = {0}; ePuckPosX = {0}; ePuckPosY = {0}

    if (t1) then
      blobCount = t1[1]
      dataSizePerBlob = t1[2]
      for i = 1, blobCount, 1 do
        blobSize[i] = t1[2 + (i - 1) * dataSizePerBlob + 1]
        blobOrientation[i] = t1[2 + (i - 1) * dataSizePerBlob + 2]
        blobPos[i] = {t1[2 + (i - 1) * dataSizePerBlob + 3], t1[2 + (i - 1) * dataSizePerBlob + 4]}
        blobPosX[i] = t1[2 + (i - 1) * dataSizePerBlob + 3]
        blobPosY[i] = t1[2 + (i - 1) * dataSizePerBlob + 4]
        blobBoxDimensions[i] = {t1[2 + (i - 1) * dataSizePerBlob + 5],
                                t1[2 + (i - 1) * dataSizePerBlob + 6]}
        -- Colour of every blob, grouped by green and red (lines 96-103)
        blobColor[i] = colorDetect(i, blobPosX, blobPosY)
        if (blobColor[i] == 'R') then
          blobRedSize[i] = blobSize[i]; blobRedPosX[i] = blobPosX[i]; blobRedPosY[i] = blobPosY[i]
        end
        if (blobColor[i] == 'G') then
          blobGreenSize[i] = blobSize[i]; blobGreenPosX[i] = blobPosX[i]; blobGreenPosY[i] = blobPosY[i]
        end
        -- Orientation, size and position of the detected e-pucks (lines 104-110)
        if (blobOrientation[i] ~= 0) then
          ePuckOrientation[i] = blobOrientation[i]
          ePuckSize[i] = blobSize[i]; ePuckPos[i] = blobPos[i]
          ePuckPosX[i] = blobPosX[i]; ePuckPosY[i] = blobPosY[i]
          flagEPuck = 1
        end
      end
    end

    s = sim.getObjectSizeFactor(bodyElements) -- scale with the robot (line 114)
    noDetectionDistance = 0.05 * s
    proxSensDist = {noDetectionDistance, noDetectionDistance, noDetectionDistance,
                    noDetectionDistance, noDetectionDistance, noDetectionDistance,
                    noDetectionDistance, noDetectionDistance}
    for i = 1, 8, 1 do
      res, dist = sim.readProximitySensor(proxSens[i])
      if (res > 0) and (dist < noDetectionDistance) then
        proxSensDist[i] = dist
      end
    end

    -- Behaviour state (lines 127-129)
    if (t <= timeSimul) then behaviour = 'avoider'
    else behaviour = 'follower' end

    -- Weight vector (lines 132-136)
    if (behaviour == 'avoider') then
      alpha = {-3 * alpha0, -2 * alpha0, -1 * alpha0, 1 * alpha0, 2 * alpha0, 3 * alpha0}
    elseif (behaviour == 'follower') then
      alpha = {3 * alpha0, 2 * alpha0, 1 * alpha0, -1 * alpha0, -2 * alpha0, -3 * alpha0}
    end

    -- Rebound avoider/follower: the angle of attack alphaR (eq. 3, lines 138-147)
    sum_alphaD = 0; sumD = 0
    for j = 1, N, 1 do
      sum_alphaD = sum_alphaD + alpha[j] * proxSensDist[j]
    end
    for j = 1, N, 1 do
      sumD = sumD + proxSensDist[j]
    end
    alphaR = sum_alphaD / sumD

    -- Foraging state: angle to the biggest green blob (eq. 4, lines 151-155)
    idx = bigBlob(blobGreenSize)
    alphaC = math.atan((blobGreenPosX[idx] - p0[1]) / (blobGreenPosY[idx] - p0[2]))

    -- Random state: a random move when no blob is seen (eq. 5, lines 157-160)
    if (math.deg(alphaC) == -90) or (math.deg(alphaC) == 90) then
      alphaC = randomGain * alphaC * math.random(-1, 1)
    end

    -- Aggregation state for 60 < t <= 120: angle to the biggest e-puck (lines 162-166)
    idxEPuck = bigBlob(ePuckSize)
    alphaEPuck = math.atan((ePuckPosX[idxEPuck] - p0[1]) / (ePuckPosY[idxEPuck] - p0[2]))

    -- Vx for avoider/follower (lines 170-187)
    threshold = 0.015
    Vx = maxVx
    if (behaviour == 'avoider') then
      if (proxSensDist[2] < threshold) or (proxSensDist[3] < threshold) or
         (proxSensDist[4] < threshold) or (proxSensDist[5] < threshold) then
        Vx = 0
        -- symmetric obstacle in front of the robot, avoider only (line 178)
        if alphaR == 0 then alphaR = pi * math.random(-1, 1) end
      end
    end
    if (behaviour == 'follower') then
      Vx = maxVx
      if (proxSensDist[2] < threshold) or (proxSensDist[3] < threshold) or
         (proxSensDist[4] < threshold) or (proxSensDist[5] < threshold) then
        Vx = 0
      end
    end

    -- Obstacle detection flag (lines 190-194)
    if (proxSensDist[1] == 0.05) and (proxSensDist[2] == 0.05) and (proxSensDist[3] == 0.05) and
       (proxSensDist[4] == 0.05) and (proxSensDist[5] == 0.05) and (proxSensDist[6] == 0.05) then
      flag = 'noObsDetection'
    else
      flag = 'ObsDetection'
    end

    -- Output omega = alpha / T (lines 196-212)
    if (t <= timeSimul) then
      if (flag == 'ObsDetection') then
        omega = alphaR / (T / 1000); flg = 'Rebound'
      elseif (flag == 'noObsDetection') then
        omega = alphaC / (T / 1000); flg = 'Camera'
      end
    else
      -- Random state: random move when no e-puck is seen
      if (math.deg(alphaEPuck) == -90) or (math.deg(alphaEPuck) == 90) then
        alphaEPuck = randomGain * alphaEPuck * math.random(-1, 1)
      end
      if (EPUCK_MEMORY == 'code') and (flagEPuck ~= 1) then
        alphaEPuck = 0
      end
      omega = alphaEPuck / (T / 1000); flg = 'ePuck'
      if (AGGREGATION_REBOUND == 'paper') and (flag == 'ObsDetection') then
        omega = alphaR / (T / 1000); flg = 'Rebound'
      end
    end

    -- Wheel angular velocities, unicycle model (eq. 2, lines 215-216)
    if WHEEL_EQUATIONS == 'code' then
      velLeft = (2 * Vx + omega * L) / (2 * R)
      velRight = (2 * Vx - omega * L) / (2 * R)
    else
      velLeft = (2 * Vx - omega * L) / (2 * R)
      velRight = (2 * Vx + omega * L) / (2 * R)
    end
    -- Wheel velocity constraints (lines 218-222)
    if (velLeft > maxWheelVel) then velLeft = maxWheelVel
    elseif (velLeft < -maxWheelVel) then velLeft = -maxWheelVel end
    if (velRight > maxWheelVel) then velRight = maxWheelVel
    elseif (velRight < -maxWheelVel) then velRight = -maxWheelVel end

    sim.setJointTargetVelocity(leftMotor, velLeft)
    sim.setJointTargetVelocity(rightMotor, velRight)

    sim.switchThread() -- the next simulation step (line 230)
  end
end

-- Handles (lines 240-252)
sim.setThreadSwitchTiming(T)
bodyElements = sim.getObjectHandle('ePuck_bodyElements')
leftMotor = sim.getObjectHandle('ePuck_leftJoint')
rightMotor = sim.getObjectHandle('ePuck_rightJoint')
ePuck = sim.getObjectHandle('ePuck')
ePuckCam = sim.getObjectHandle('ePuck_camera')
ePuckBase = sim.getObjectHandle('ePuck_base')
ledLight = sim.getObjectHandle('ePuck_ledLight')

proxSens = {-1, -1, -1, -1, -1, -1, -1, -1}
for i = 1, 8, 1 do
  proxSens[i] = sim.getObjectHandle('ePuck_proxSensor' .. i)
end

res, err = xpcall(threadFunction, function(err) return debug.traceback(err) end)
if not res then
  sim.addStatusbarMessage('Lua runtime error: ' .. err)
end

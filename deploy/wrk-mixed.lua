-- wrk script for deploy/scale-out.sh: a random mix of single operations and 64-item batches, and
-- one JSON line of totals at the end (non_2xx counts every answer that was not 2xx).
local q = '{"w":0.9,"x":0.1,"y":0.3,"z":0.3}'
local quats, vecs = {}, {}
for i = 1, 64 do
  quats[#quats + 1] = "0.8,0.2,0.4,0.4"
  vecs[#vecs + 1] = string.format("1.0,%d.0,-2.0", i)
end
local qs, vs = table.concat(quats, ","), table.concat(vecs, ",")
local bodies = {
  { "/v1/multiply", '{"a":' .. q .. ',"b":' .. q .. '}' },
  { "/v1/rotate_vector", '{"q":' .. q .. ',"v":[1,2,3]}' },
  { "/v1/rotate_vectors", '{"quaternions":[' .. qs .. '],"vectors":[' .. vs .. ']}' },
  { "/v1/compose", '{"a":[' .. qs .. '],"b":[' .. qs .. ']}' },
}
local headers = { ["Content-Type"] = "application/json" }

request = function()
  local b = bodies[math.random(#bodies)]
  return wrk.format("POST", b[1], headers, b[2])
end

done = function(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    'WRK_JSON {"requests":%d,"seconds":%.1f,"rps":%d,"non_2xx":%d,"connect":%d,"read":%d,' ..
    '"write":%d,"timeout":%d,"p50_ms":%.2f,"p99_ms":%.2f}\n',
    summary.requests, summary.duration / 1e6, summary.requests / (summary.duration / 1e6),
    e.status, e.connect, e.read, e.write, e.timeout,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000))
end

// The live view's page (skein-monitor --http): one self-contained HTML file, no outside
// resources. It follows /events (server-sent events, one JSON snapshot per update; see
// LiveView in main.cpp) and draws the top view of the swarm (each vehicle with its id,
// heading, slot and trail, its safe-radius circle, avoidance pairs in red), strip charts of
// the worst formation error and the closest pair, and a table of each vehicle's role, mode,
// the link latency it measured and its sample's age here. A vehicle off tracking is labelled
// with its mode in the top view. Vehicle colours are skein plot's palette (docs/figures.md). The server
// writes the newest snapshot into the page in place of /*SNAPSHOT*/null, so the first
// frame is drawn while the page loads, with no request of its own.
#pragma once

namespace skein::monitor_app {

inline const char* kLivePage = R"HTML(<!doctype html>
<html><head><meta charset="utf-8"><title>skein live</title>
<style>
body{font-family:sans-serif;margin:0;display:grid;grid-template-columns:minmax(420px,2fr) 1fr;gap:8px;padding:8px;background:#fafafa}
#top{width:100%;height:58vh;background:#fff;border:1px solid #ccc}
.strip{width:100%;height:14vh;background:#fff;border:1px solid #ccc;margin-top:6px}
table{border-collapse:collapse;width:100%;font-size:13px}td,th{border-bottom:1px solid #ddd;padding:3px 6px;text-align:left}
.silent{color:#b00;font-weight:bold}.hover{color:#b60}.extrapolating{color:#a80}
#status{font-size:14px;margin-bottom:6px}
</style></head><body>
<div><div id="status">waiting for the swarm...</div><canvas id="top"></canvas>
<canvas id="err" class="strip"></canvas><canvas id="sep" class="strip"></canvas></div>
<div><table><thead><tr><th>id</th><th>role</th><th>mode</th><th>term</th><th title="what the follower measured on its leader's reference link">link latency (s)</th><th title="how old its newest state is at this monitor">age here (s)</th><th>avoiding</th></tr></thead>
<tbody id="vehicles"></tbody></table><p id="note"></p></div>
<script>
const palette=["#4477AA","#EE6677","#228833","#CCBB44","#66CCEE","#AA3377","#332288","#117733","#882255","#DDCC77","#44AA99","#BBBBBB"];
const colour=id=>palette[id%palette.length];
const trails={}, errs=[], seps=[];
let last=null;
function fit(c){const r=c.getBoundingClientRect();c.width=r.width;c.height=r.height;return c.getContext("2d");}
function drawTop(s){
  const c=document.getElementById("top"), g=fit(c);
  const vs=s.vehicles.filter(v=>!v.silent);
  if(!vs.length)return;
  let cx=0,cy=0;vs.forEach(v=>{cx+=v.x;cy+=v.y;});cx/=vs.length;cy/=vs.length;
  let span=Math.max(8,...vs.map(v=>2.5*Math.max(Math.abs(v.x-cx),Math.abs(v.y-cy))+2*s.safe_radius_m));
  const k=Math.min(c.width,c.height)/span;
  const X=x=>c.width/2+(x-cx)*k, Y=y=>c.height/2-(y-cy)*k;
  g.strokeStyle="#eee";g.lineWidth=1;
  const step=Math.pow(10,Math.floor(Math.log10(span/4)));
  for(let x=Math.floor((cx-span)/step)*step;x<cx+span;x+=step){g.beginPath();g.moveTo(X(x),0);g.lineTo(X(x),c.height);g.stroke();}
  for(let y=Math.floor((cy-span)/step)*step;y<cy+span;y+=step){g.beginPath();g.moveTo(0,Y(y));g.lineTo(c.width,Y(y));g.stroke();}
  g.fillStyle="#666";g.font="11px sans-serif";g.fillText("grid "+step+" m",6,c.height-6);
  for(const v of s.vehicles){
    const t=trails[v.id]||[];
    g.strokeStyle=colour(v.id);g.globalAlpha=0.5;g.beginPath();
    t.forEach((p,i)=>i?g.lineTo(X(p[0]),Y(p[1])):g.moveTo(X(p[0]),Y(p[1])));g.stroke();g.globalAlpha=1;
  }
  for(const v of s.vehicles){
    if(v.avoiding>=0){const o=s.vehicles.find(w=>w.id==v.avoiding);
      if(o){g.strokeStyle="#d00";g.lineWidth=3;g.beginPath();g.moveTo(X(v.x),Y(v.y));g.lineTo(X(o.x),Y(o.y));g.stroke();g.lineWidth=1;}}
  }
  for(const v of s.vehicles){
    const col=v.silent?"#999":colour(v.id);
    if(v.slot){g.strokeStyle=col;g.setLineDash([2,2]);g.beginPath();g.arc(X(v.slot[0]),Y(v.slot[1]),5,0,7);g.stroke();g.setLineDash([]);}
    g.strokeStyle=col;g.setLineDash([6,4]);g.beginPath();g.arc(X(v.x),Y(v.y),s.safe_radius_m*k,0,7);g.stroke();g.setLineDash([]);
    g.fillStyle=col;g.beginPath();g.arc(X(v.x),Y(v.y),6,0,7);g.fill();
    g.strokeStyle=col;g.lineWidth=2;g.beginPath();g.moveTo(X(v.x),Y(v.y));
    g.lineTo(X(v.x)+14*Math.cos(v.heading),Y(v.y)-14*Math.sin(v.heading));g.stroke();g.lineWidth=1;
    const off=v.silent?" silent":(v.mode!="tracking"?" "+v.mode:"");
    g.fillStyle=off?"#b60":"#000";g.font="12px sans-serif";g.fillText((v.role=="leader"?"L":"")+v.id+off,X(v.x)+8,Y(v.y)-8);
  }
}
function strip(id,data,label,limit){
  const c=document.getElementById(id),g=fit(c);
  if(data.length<2)return;
  const t0=data[data.length-1][0]-60, pts=data.filter(p=>p[0]>=t0);
  const hi=Math.max(limit||0,...pts.map(p=>p[1]))*1.1||1;
  const X=t=>(t-t0)/60*c.width, Y=v=>c.height-v/hi*c.height;
  g.strokeStyle="#333";g.beginPath();pts.forEach((p,i)=>i?g.lineTo(X(p[0]),Y(p[1])):g.moveTo(X(p[0]),Y(p[1])));g.stroke();
  if(limit){g.strokeStyle="#d00";g.setLineDash([4,3]);g.beginPath();g.moveTo(0,Y(limit));g.lineTo(c.width,Y(limit));g.stroke();g.setLineDash([]);}
  g.fillStyle="#000";g.font="12px sans-serif";g.fillText(label+": "+pts[pts.length-1][1].toFixed(3)+" m (last 60 s; axis to "+hi.toPrecision(3)+" m)",6,14);
}
function table(s){
  const body=document.getElementById("vehicles");
  for(const v of s.vehicles){
    let row=body.querySelector('tr[data-vehicle="'+v.id+'"]');
    if(!row){row=document.createElement("tr");row.setAttribute("data-vehicle",v.id);body.appendChild(row);}
    const mode=v.silent?"silent":v.mode;
    row.innerHTML='<td><span style="color:'+colour(v.id)+'">&#9679;</span> '+v.id+'</td><td>'+v.role+'</td><td class="'+mode+'">'+mode+
      '</td><td>'+v.term+'</td><td>'+(v.link_latency_s==null?"-":v.link_latency_s.toFixed(3))+'</td><td>'+(v.age_s==null?"-":v.age_s.toFixed(3))+
      '</td><td>'+(v.avoiding>=0?v.avoiding:"")+'</td>';
  }
}
function show(s){
  last=s;
  for(const v of s.vehicles){if(v.silent)continue;(trails[v.id]=trails[v.id]||[]).push([v.x,v.y]);if(trails[v.id].length>600)trails[v.id].shift();}
  errs.push([s.t_s,s.max_formation_error_m]);seps.push([s.t_s,s.min_separation_m]);
  if(errs.length>3000){errs.shift();seps.shift();}
  render(s);
}
function render(s){
  document.getElementById("status").textContent=s.scenario+"  t = "+s.t_s.toFixed(1)+" s ("+s.percent.toFixed(1)+" %)  closest "+
    (isFinite(s.min_separation_m)?s.min_separation_m.toFixed(2)+" m ("+s.pair.join("-")+")":"-")+"  worst formation error "+s.max_formation_error_m.toFixed(3)+" m"+
    (s.sent_bytes_per_vehicle_s!=null?"  sent "+(s.sent_bytes_per_vehicle_s/1000).toFixed(1)+" kB/vehicle-s":"");
  drawTop(s);strip("err",errs,"worst formation error");strip("sep",seps,"closest pair",s.min_separation_limit_m);table(s);
}
const initial=/*SNAPSHOT*/null;  // the newest snapshot, written in by the server
const history=/*HISTORY*/[];     // and the strip charts' last 60 s: [t, error, closest]
for(const p of history){errs.push([p[0],p[1]]);seps.push([p[0],p[2]==null?Infinity:p[2]]);}
if(initial&&initial.vehicles)show(initial);
const es=new EventSource("events");
es.onmessage=e=>show(JSON.parse(e.data));
es.onerror=()=>{document.getElementById("note").textContent="the monitor is gone (the flight has ended, or it died)";};
window.onresize=()=>{if(last)render(last);};
</script></body></html>
)HTML";

}  // namespace skein::monitor_app

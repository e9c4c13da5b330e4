// Loads the dashboard; says so plainly when its libraries are not installed (`make` runs npm ci).
import("/static/app.js").catch((err) => {
  const box = document.getElementById("notice");
  box.className = "error";
  box.textContent = `the dashboard could not load (${err.message}): are its libraries installed?` +
    " Run `make` (it runs `npm ci`) and restart `grasper serve`.";
});
